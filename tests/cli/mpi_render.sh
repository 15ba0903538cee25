#!/usr/bin/env bash
# mpirun -np P drc render (DRC_MPI builds only): for P = 1, 2 and 4 (oversubscribed),
# first_hit, mip and xray, on a built-in scene and on a raw file read slab by slab, the PNG, the
# ray image and the screen depth are byte-identical to the single-process render, and so are the
# JSON counters; --verify proves exactly-once across the ranks. Usage: mpi_render.sh DRC_BINARY
set -euo pipefail
DRC=$1
PY=/usr/bin/python3
command -v mpirun >/dev/null || { echo "no mpirun: skipped"; exit 77; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

# A raw volume with an odd slab count (z = 27 over 2 and 4 ranks), values 0..255.
$PY -c "
import numpy as np
rng = np.random.default_rng(3)
v = (rng.random((27, 22, 19)) ** 3 * 255).astype(np.uint8)   # z, y, x: x fastest on disk
v.tofile('$dir/noise_19x22x27_uint8.raw')"

same_counters() {  # same_counters A.json B.json: rays.* and visits.tested equal
  $PY - "$1" "$2" <<'PYEOF'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for k in ("rectangle", "crossing", "hit"):
    assert a["rays"][k] == b["rays"][k], f"rays.{k}: {a['rays'][k]} vs {b['rays'][k]}"
assert a["visits"]["tested"] == b["visits"]["tested"], f"visits.tested {a['visits']['tested']} vs {b['visits']['tested']}"
assert b["mpi"]["voxels_tested"] >= b["visits"]["tested"]
PYEOF
}

checks=0
run_case() {  # run_case NAME VOLUME-OPTIONS... -- RENDER-OPTIONS...
  local name=$1; shift
  local args=("$@")
  "$DRC" render "${args[@]}" --out "$dir/$name.png" --ray-image "$dir/$name.pfm" --depth "$dir/$name.depth.pfm" \
    --json "$dir/$name.json" 2>/dev/null
  for np in 1 2 4; do
    mpirun -np "$np" "$DRC" render "${args[@]}" --out "$dir/$name.$np.png" --ray-image "$dir/$name.$np.pfm" \
      --depth "$dir/$name.$np.depth.pfm" --json "$dir/$name.$np.json" 2>"$dir/log" || { cat "$dir/log"; exit 1; }
    for f in png pfm depth.pfm; do
      cmp -s "$dir/$name.$f" "$dir/$name.$np.$f" || { echo "$name -np $np: $f differs from one process"; exit 1; }
    done
    same_counters "$dir/$name.json" "$dir/$name.$np.json" || { echo "$name -np $np: counters differ"; exit 1; }
    checks=$((checks + 1))
  done
}

for proj in first_hit mip xray; do
  for dir_ in 3,5,7 7,-3,-2 1,0,0; do
    run_case "c60_${proj}_${dir_//,/_}" --scene c60 --dims 32 --dir "$dir_" --projection "$proj"
  done
  run_case "raw_${proj}" --volume "$dir/noise_19x22x27_uint8.raw" --threshold 200 --dir -2,3,-5 --projection "$proj"
done
run_case "c60_visit_all" --scene c60 --dims 32 --dir 3,5,7 --no-early-termination

# --verify: exactly once across ranks (visit-all, mip, xray), the global histogram equal to one
# process's, the combined first-hit image equal to the bricks' full-scan references.
for mode in "--no-early-termination" "--projection mip" "--projection xray" ""; do
  # shellcheck disable=SC2086
  "$DRC" render --scene c60 --dims 32 --dir 7,-3,-2 $mode --verify --json "$dir/v1.json" 2>/dev/null
  # shellcheck disable=SC2086
  mpirun -np 4 "$DRC" render --scene c60 --dims 32 --dir 7,-3,-2 $mode --verify --json "$dir/v4.json" 2>"$dir/log" ||
    { cat "$dir/log"; exit 1; }
  $PY - "$dir/v1.json" "$dir/v4.json" "$mode" <<'PYEOF'
import json, sys
one, mpi = (json.load(open(p))["visits"] for p in sys.argv[1:3])
mode = sys.argv[3]
assert mpi["verified"] is True, mpi
if mode:  # every voxel once
    assert mpi["tested_exactly_once"] is True and one["histogram"] == mpi["histogram"], (one["histogram"], mpi["histogram"])
else:
    assert mpi["ray_image_exact"] is True and mpi["no_repeats"] is True
    assert mpi["histogram"]["2"] == 0 and mpi["histogram"]["3+"] == 0
PYEOF
  checks=$((checks + 1))
done

# Refusals: one line from rank 0, non-zero exit, nothing written.
set +e
mpirun -np 2 "$DRC" render --scene c60 --dims 16 --dir 1,2,3 --kernel dda --out "$dir/no.png" 2>"$dir/e"
rc=$?
set -e
[[ $rc -ne 0 && ! -e "$dir/no.png" && $(grep -c "^drc: error: .*--kernel dda" "$dir/e") -eq 1 ]] ||
  { echo "expected one refusal of --kernel dda under mpirun"; cat "$dir/e"; exit 1; }
echo "mpi_render: $checks cases identical to one process at P = 1, 2, 4; verify exactly-once"
