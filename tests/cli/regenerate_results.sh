#!/usr/bin/env bash
# tools/regenerate_results.sh's checks before it measures anything: --help and --list, an unknown
# step or argument refused with one line (exit 2), a tree with changes outside results/ refused
# (exit 1, no log written), and changes under results/ alone let it go on (here to a stand-in
# setup.sh that stops it). Runs on a scratch git repository holding a copy of the script, so that
# nothing is built or timed.
# Usage: regenerate_results.sh SOURCE_DIR
set -euo pipefail
SRC=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/repo/tools" "$dir/repo/results"
cp "$SRC/tools/regenerate_results.sh" "$dir/repo/tools/"
printf '#!/bin/sh\necho reached-setup >&2\nexit 3\n' >"$dir/repo/setup.sh"
chmod +x "$dir/repo/setup.sh"
echo old >"$dir/repo/results/a.json"
git -C "$dir/repo" init -q
git -C "$dir/repo" add -A
git -C "$dir/repo" -c user.name=t -c user.email=t@t commit -qm init
R=$dir/repo/tools/regenerate_results.sh

expect() {  # expect RC WHAT ARGS...: exit code RC and a one-line stderr containing WHAT
  local want=$1 what=$2 rc
  shift 2
  set +e
  "$R" "$@" >"$dir/out" 2>"$dir/err"
  rc=$?
  set -e
  [[ $rc -eq $want ]] || { echo "regenerate_results $*: exit $rc, want $want"; cat "$dir/err"; exit 1; }
  grep -qF -- "$what" "$dir/err" || { echo "regenerate_results $*: stderr lacks '$what'"; cat "$dir/err"; exit 1; }
}

help=$("$R" --help)
grep -q "from a clean tree" <<<"$help" || { echo "--help has no usage"; exit 1; }
list=$("$R" --list)
[[ $(wc -l <<<"$list") -eq 10 ]] || { echo "--list: want 10 steps"; echo "$list"; exit 1; }
grep -q "^paper_table " <<<"$list" || { echo "--list lacks paper_table"; echo "$list"; exit 1; }
expect 2 "unknown step 'nope'" --only paper_table,nope
[[ $(wc -l <"$dir/err") -eq 1 ]] || { echo "unknown step: more than one line"; cat "$dir/err"; exit 1; }
expect 2 "--only needs" --only
expect 2 "unknown argument '--bogus'" --bogus
# Changes under results/ do not make the tree dirty: the script goes on to setup.sh.
echo new >"$dir/repo/results/a.json"
expect 3 "reached-setup" --only hard_cases
# A change outside results/ (tracked or untracked) is refused before anything runs.
echo x >"$dir/repo/stray.cpp"
expect 1 "changes outside results/" --only hard_cases
grep -q "stray.cpp" "$dir/err" || { echo "the refusal does not name the file"; exit 1; }
[[ ! -e $dir/repo/results/regenerate_log.md ]] || { echo "a refused run wrote the log"; exit 1; }
echo "regenerate_results: usage, bad arguments and the clean-tree check"
