#!/usr/bin/env bash
# drc refuses bad input with one clear line on stderr, a non-zero exit and no output file:
# missing raw file, wrong size, unknown dtype, zero direction, unknown kernel, unknown scene,
# bad --dims. Usage: cli_errors.sh /path/to/drc
set -u
DRC=${1:?usage: cli_errors.sh /path/to/drc}
SRC=$(cd "$(dirname "$0")/../.." && pwd)  # the source tree, for its configs
[[ -x $DRC ]] || { echo "FAIL: drc binary '$DRC' is not executable" >&2; exit 1; }
DRC=$(cd "$(dirname "$DRC")" && pwd)/$(basename "$DRC")  # absolute: the script changes directory
WORK=$(mktemp -d "${TMPDIR:-/tmp}/drc_cli_errors.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 1
head -c 64 /dev/zero >cube_4x4x4_uint8.raw
head -c 10 /dev/zero >short_4x4x4_uint8.raw
head -c 64 /dev/zero >plain.raw
failures=0

# expect_refusal NAME KEYWORD ARGS...: the run must exit non-zero, print nothing on stdout,
# exactly one line on stderr starting with "drc: error:" and containing KEYWORD, and leave no
# output file (nor a temporary one) behind. ALLOW_STDOUT=1 tolerates an informative stdout.
expect_refusal() {
  local name=$1 keyword=$2
  shift 2
  rm -rf out && mkdir out
  "$DRC" "$@" >stdout.txt 2>stderr.txt
  local rc=$? problem=""
  local lines
  lines=$(wc -l <stderr.txt)
  if ((rc == 0)); then problem+=" exit status 0;"; fi
  if ((lines != 1)); then problem+=" $lines lines on stderr;"; fi
  if ! head -n1 stderr.txt | grep -q '^drc: error: '; then problem+=" stderr does not start with 'drc: error:';"; fi
  if ! grep -qi -- "$keyword" stderr.txt; then problem+=" stderr lacks '$keyword';"; fi
  if [[ -s stdout.txt && -z ${ALLOW_STDOUT:-} ]]; then problem+=" stdout not empty;"; fi
  if [[ -n $(ls -A out) ]]; then problem+=" wrote $(ls -A out | tr '\n' ' ');"; fi
  if [[ -n $problem ]]; then
    echo "FAIL $name (drc $*):$problem" >&2
    sed 's/^/  stderr: /' stderr.txt >&2
    failures=$((failures + 1))
  else
    echo "ok   $name: $(cat stderr.txt)"
  fi
}

OUT=(--out out/x.png --json out/x.json --ray-image out/x.pfm --depth out/d.pfm)
expect_refusal "missing file" "no such file" render --volume nothere_4x4x4_uint8.raw --dir 1,2,3 "${OUT[@]}"
expect_refusal "missing file, explicit dims" "no such file" render --volume nothere.raw --dims 4,4,4 --dtype uint8 --dir 1,2,3 "${OUT[@]}"
expect_refusal "wrong size" "10 bytes" render --volume short_4x4x4_uint8.raw --dir 1,2,3 "${OUT[@]}"
expect_refusal "wrong size for --dims" "bytes" render --volume plain.raw --dims 4,4,5 --dir 1,2,3 "${OUT[@]}"
expect_refusal "wrong size for --dtype" "bytes" render --volume plain.raw --dims 4,4,4 --dtype uint16 --dir 1,2,3 "${OUT[@]}"
expect_refusal "unknown dtype" "dtype" render --volume cube_4x4x4_uint8.raw --dtype int7 --dir 1,2,3 "${OUT[@]}"
expect_refusal "unknown fr-depth" "fr_depth" render --scene c60 --dims 16 --dir 1,2,3 --fr-depth middle "${OUT[@]}"
expect_refusal "scene value out of range" "value" render --scene c60 --dims 16 --param value=300 --dir 1,2,3 "${OUT[@]}"
expect_refusal "unknown kernel openvdb-like" "known kernels" render --scene c60 --dims 16 --kernel openvdbx --dir 1,2,3 "${OUT[@]}"
expect_refusal "no dims for a plain name" "dims" render --volume plain.raw --dir 1,2,3 "${OUT[@]}"
expect_refusal "zero direction" "zero" render --volume cube_4x4x4_uint8.raw --dir 0,0,0 "${OUT[@]}"
expect_refusal "zero direction, scene" "zero" render --scene c60 --dims 16 --dir 0,0,0 "${OUT[@]}"
expect_refusal "overflowing direction" "2^62" render --scene c60 --dims 16 --dir 4611686018427387903,1,1 "${OUT[@]}"
expect_refusal "unknown kernel" "kernel" render --scene c60 --dims 16 --dir 1,2,3 --kernel nosuchkernel "${OUT[@]}"
expect_refusal "unknown scene" "scene" render --scene nosuchscene --dims 16 --dir 1,2,3 "${OUT[@]}"
expect_refusal "bad --dims: two values" "dims" render --scene c60 --dims 8,8 --dir 1,2,3 "${OUT[@]}"
expect_refusal "bad --dims: zero" "dims" render --scene c60 --dims 0,8,8 --dir 1,2,3 "${OUT[@]}"
expect_refusal "bad --dims: negative" "dims" render --scene c60 --dims -4 --dir 1,2,3 "${OUT[@]}"
expect_refusal "bad --dims: text" "dims" render --scene c60 --dims abc --dir 1,2,3 "${OUT[@]}"
expect_refusal "bad --dims for a raw file" "dims" render --volume cube_4x4x4_uint8.raw --dims 4,4 --dir 1,2,3 "${OUT[@]}"
expect_refusal "scene without --dims" "dims" render --scene c60 --dir 1,2,3 "${OUT[@]}"
# --ray prints the view's description on stdout before it checks the ray.
ALLOW_STDOUT=1 expect_refusal "ray outside the rectangle" "outside" render --scene c60 --dims 16 --dir 1,2,3 --ray 1000,0
expect_refusal "montage, unknown scene" "scene" montage --scene nosuchscene --dims 16 --out out/m.png
expect_refusal "montage, missing file" "no such file" montage --volume nothere_4x4x4_uint8.raw --out out/m.png

echo '{"cases": [' >bad_hard.json
expect_refusal "hardcases, missing config" "no such file" hardcases --config nothere.json --out out/h.md --quiet
expect_refusal "hardcases, malformed config" "bad_hard.json" hardcases --config bad_hard.json --out out/h.md --quiet
expect_refusal "hardcases, unknown kernel" "kernel" hardcases --config "$SRC/configs/hard_cases.json" --kernel nosuch --out out/h.md --quiet
expect_refusal "hardcases, unknown case" "case" hardcases --config "$SRC/configs/hard_cases.json" --case nosuch --out out/h.md --quiet

if ((failures > 0)); then
  echo "cli_errors: $failures failure(s)" >&2
  exit 1
fi
echo "cli_errors: all refusals clean"
