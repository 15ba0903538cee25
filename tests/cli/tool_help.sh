#!/usr/bin/env bash
# tools/performance.sh and tools/paper_table.sh: --help prints the header with its usage line
# (exit 0), and an unknown argument is refused with one line on stderr (exit 2) before anything
# is installed, built or measured (each runs from a scratch copy whose setup.sh and build would
# fail loudly if reached).
# Usage: tool_help.sh SOURCE_DIR
set -euo pipefail
SRC=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/tools"
cp "$SRC/tools/performance.sh" "$SRC/tools/paper_table.sh" "$dir/tools/"
printf '#!/bin/sh\necho reached-setup >&2\nexit 3\n' >"$dir/setup.sh"
chmod +x "$dir/setup.sh"

for tool in performance paper_table; do
  T=$dir/tools/$tool.sh
  for h in --help -h; do
    out=$("$T" "$h")
    grep -q "^Usage: tools/$tool.sh" <<<"$out" || { echo "$tool.sh $h prints no usage line"; exit 1; }
  done
  for bad in --bogus "a b" -x; do
    set +e
    # shellcheck disable=SC2086  # "a b": two arguments on purpose
    "$T" $bad >"$dir/out" 2>"$dir/err"
    rc=$?
    set -e
    [[ $rc -eq 2 ]] || { echo "$tool.sh $bad: exit $rc, want 2"; cat "$dir/err"; exit 1; }
    [[ $(wc -l <"$dir/err") -eq 1 ]] || { echo "$tool.sh $bad: stderr is not one line"; cat "$dir/err"; exit 1; }
    grep -q "^$tool: unknown argument" "$dir/err" || { echo "$tool.sh $bad: no 'unknown argument'"; cat "$dir/err"; exit 1; }
    [[ ! -s "$dir/out" ]] || { echo "$tool.sh $bad wrote to stdout"; exit 1; }
  done
done
echo "tool_help: ok"
