#!/usr/bin/env bash
# tools/performance_peers.py on a tiny sweep of the four kernels it compares (fr_slice, fr_bits,
# volpack, openvdb at 16^3, two scenes, two views, with timing.threshold_change): the report has
# every section (and what each kernel prepared on a threshold change), a row per
# (scene, dims), verdicts that name met or missed, and refuses a missing results file with one
# line. No timing is asserted (timed claims live in result files).
# Usage: performance_peers.sh DRC_BINARY SOURCE_DIR. Exits 77 without volpack or openvdb.
set -euo pipefail
DRC=$1
SRC=$2
"$SRC/tools/performance_peers.sh" --help | grep -q "^Usage: tools/performance_peers.sh" ||
  { echo "performance_peers.sh --help prints no usage"; exit 1; }
for k in volpack openvdb; do
  "$DRC" list | grep -qw "$k" || { echo "SKIP performance_peers: no $k kernel in this build"; exit 77; }
done
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat >"$dir/cfg.json" <<JSON
{"experiment": "performance_peers", "output": "$dir/performance_peers.json",
 "setup": {"seed": 1, "scenes": ["c60", "spheres"]},
 "sweep": {"kernels": ["fr_slice", "fr_bits", "volpack", "openvdb"], "dims": 16,
           "views": [[3, 5, 7], [1, 1, 1]], "threads": [1], "projection": "first_hit",
           "normals": "none", "shading": "none"},
 "timing": {"repetitions": 3, "threshold_change": 1}, "verify": false}
JSON
"$DRC" run "$dir/cfg.json" --quiet 2>/dev/null
/usr/bin/python3 "$SRC/tools/performance_peers.py" "$dir" 2>"$dir/err"
md=$dir/performance_peers.md
for want in "## Frame, 1 thread" "## The bit-sliced cast and the image stages (fr_bits)" \
  "## Time to the first image after a threshold change" "fr_bits: the new preparation is built from the kept one (derived)" \
  "fr_slice: the kept preparation serves the new threshold as it is (served)" \
  "## Time to the first image from nothing" "| c60 | 16^3 |" "| spheres | 16^3 |" \
  "target <= 0.2 met in" "target <= 0.05 met in" "commit"; do
  grep -qF "$want" "$md" || { echo "performance_peers.md lacks '$want':"; cat "$md"; exit 1; }
done
grep -Eq "\((met|missed)\)" "$md" || { echo "no verdict in the report"; exit 1; }
set +e
/usr/bin/python3 "$SRC/tools/performance_peers.py" "$dir/none" >/dev/null 2>"$dir/err"
rc=$?
set -e
[[ $rc -ne 0 && $(wc -l <"$dir/err") -eq 1 ]] || { echo "missing results: exit $rc"; cat "$dir/err"; exit 1; }
echo "performance_peers: report sections, rows and verdicts"
