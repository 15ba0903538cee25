#!/usr/bin/env bash
# A raw volume written by a tool we did not write (numpy) renders through the CLI, and the JSON's
# counters equal what fr-lines.md §1-3, §6 predicts, recomputed here in numpy from the spec and the
# JSON's integer direction: rays.rectangle, rays.crossing, rays.hit, visits.tested, the verification
# verdicts and the visit histogram, in first-hit and visit-all modes; the dims and dtype come from
# the file name (and, for a plain name, from --dims/--dtype).
# Usage: cli_raw_volume.sh /path/to/drc. Exits 77 (ctest: skipped) if /usr/bin/python3 lacks numpy.
set -u
DRC=${1:?usage: cli_raw_volume.sh /path/to/drc}
[[ -x $DRC ]] || { echo "FAIL: drc binary '$DRC' is not executable" >&2; exit 1; }
DRC=$(cd "$(dirname "$DRC")" && pwd)/$(basename "$DRC")  # absolute: the script changes directory
PY=/usr/bin/python3
if ! [[ -x $PY ]] || ! "$PY" -c 'import numpy' 2>/dev/null; then
  echo "SKIP cli_raw_volume: $PY with numpy is not available (setup.sh installs python3-numpy)"
  exit 77
fi
WORK=$(mktemp -d "${TMPDIR:-/tmp}/drc_cli_raw.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 1

"$PY" - <<'PYEOF' || { echo "FAIL: numpy could not write the volume" >&2; exit 1; }
import numpy as np
nx, ny, nz = 40, 32, 24
z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
r = np.sqrt((x - 17.3) ** 2 + (y - 14.6) ** 2 + (z - 12.1) ** 2)
vol = np.clip(3000.0 - 250.0 * r, 0, 65535).astype("<u2")  # x fastest: C order of (z, y, x)
vol[2:5, 3:6, 30:36] = 4000  # a small off-centre box so the image is not symmetric
vol.tofile("ball_40x32x24_uint16.raw")
PYEOF
cp ball_40x32x24_uint16.raw plain.raw

failures=0
run() {  # run NAME ARGS...: drc render must succeed
  local name=$1
  shift
  if ! "$DRC" render "$@" 2>"$name.stderr"; then
    echo "FAIL $name: drc render $* exited non-zero" >&2
    sed 's/^/  stderr: /' "$name.stderr" >&2
    failures=$((failures + 1))
    return 1
  fi
}
check() {  # check NAME JSON MODE [DIMS_FROM]: compare the JSON with the spec's prediction
  "$PY" - "$1" "$2" "$3" <<'PYEOF' || failures=$((failures + 1))
import json, sys
import numpy as np
name, path, mode = sys.argv[1:4]
rec = json.load(open(path))
vol = np.fromfile("ball_40x32x24_uint16.raw", dtype="<u2").reshape(24, 32, 40)
n = (40, 32, 24)
threshold = 1000
problems = []
def expect(what, got, want):
    if got != want:
        problems.append(f"{what}: got {got!r}, expected {want!r}")
expect("dims", rec["dims"], list(n))
expect("volume.dtype", rec["volume"]["dtype"], "uint16")
expect("threshold", rec["threshold"], threshold)
d = rec["view"]["direction"]
# fr-lines.md §1: major axis (first index of max |d_i|), Y < Z the others, signs (0 counts as +).
mx = max(abs(v) for v in d)
M = [i for i in range(3) if abs(d[i]) == mx][0]
Y, Z = [i for i in range(3) if i != M]
w, a1, a2 = abs(d[M]), abs(d[Y]), abs(d[Z])
c = w // 2
p = np.meshgrid(np.arange(n[0]), np.arange(n[1]), np.arange(n[2]), indexing="ij")
vals = vol.transpose(2, 1, 0)  # vals[p0, p1, p2]
q = [p[i] if d[i] >= 0 else n[i] - 1 - p[i] for i in range(3)]
x, y, z = q[M], q[Y], q[Z]
F = lambda a, t: (a * t + c) // w  # numpy // is the true floor
k1 = F(a1, x) - y
k2 = F(a2, x) - z
depth = (w * x + a1 * y + a2 * z + c) // w
X, YD, ZD = n[M], n[Y], n[Z]
k1min, k1max = F(a1, 0) - (YD - 1), F(a1, X - 1)
k2min, k2max = F(a2, 0) - (ZD - 1), F(a2, X - 1)
k2n = k2max - k2min + 1
rays = ((k1 - k1min) * k2n + (k2 - k2min)).ravel()
assert rays.min() >= 0 and rays.max() < (k1max - k1min + 1) * k2n
obj = (vals >= threshold).ravel()
first = np.full((k1max - k1min + 1) * k2n, np.iinfo(np.int64).max)
np.minimum.at(first, rays[obj], depth.ravel()[obj])
visited = depth.ravel() <= first[rays]  # rays without a hit: first = max, every voxel visited
total = int(n[0] * n[1] * n[2])
expect("view.w", rec["view"]["w"], w)
expect("view.k1_range", rec["view"]["k1_range"], [int(k1min), int(k1max)])
expect("view.k2_range", rec["view"]["k2_range"], [int(k2min), int(k2max)])
expect("rays.rectangle", rec["rays"]["rectangle"], int((k1max - k1min + 1) * k2n))
expect("rays.crossing", rec["rays"]["crossing"], int(np.unique(rays).size))
expect("rays.hit", rec["rays"]["hit"], int(np.unique(rays[obj]).size))
if rec["rays"]["hit"] <= 0:
    problems.append("rays.hit is 0: the ball was not seen")
v = rec["visits"]
expect("visits.verified", v.get("verified"), True)
expect("visits.ray_image_exact", v.get("ray_image_exact"), True)
if mode == "first-hit":
    expect("visits.tested", v["tested"], int(visited.sum()))
    expect("visits.tested_front_set_exact", v.get("tested_front_set_exact"), True)
    expect("visits.histogram", v["histogram"], {"0": total - int(visited.sum()), "1": int(visited.sum()), "2": 0, "3+": 0})
    if not v["tested"] < total:
        problems.append("first-hit mode visited every voxel: early termination did nothing")
else:
    expect("visits.tested", v["tested"], total)
    expect("visits.tested_exactly_once", v.get("tested_exactly_once"), True)
    expect("visits.histogram", v["histogram"], {"0": 0, "1": total, "2": 0, "3+": 0})
if problems:
    print(f"FAIL {name} ({path}, direction {d}):", file=sys.stderr)
    for m in problems:
        print("  " + m, file=sys.stderr)
    sys.exit(1)
print(f"ok   {name}: direction {d}, rays.hit {rec['rays']['hit']}, visits.tested {v['tested']}")
PYEOF
}
png_ok() {  # png_ok FILE: exists and starts with the PNG signature
  if ! [[ -s $1 ]] || [[ $(head -c 8 "$1" | od -An -tx1 | tr -d ' \n') != 89504e470d0a1a0a ]]; then
    echo "FAIL: $1 is not a PNG" >&2
    failures=$((failures + 1))
  fi
}

COMMON=(--threshold 1000 --azimuth 30 --elevation 20 --verify)
if run named --volume ball_40x32x24_uint16.raw "${COMMON[@]}" --out x.png --json x.json; then
  png_ok x.png
  check "named file, first-hit" x.json first-hit
fi
if run visit_all --volume ball_40x32x24_uint16.raw "${COMMON[@]}" --no-early-termination --json all.json; then
  check "named file, visit-all" all.json visit-all
fi
if run plain --volume plain.raw --dims 40,32,24 --dtype uint16 "${COMMON[@]}" --out p.png --json p.json; then
  png_ok p.png
  check "plain name with --dims/--dtype, first-hit" p.json first-hit
fi
if run mirrored --volume ball_40x32x24_uint16.raw --threshold 1000 --dir -700,-1024,333 --verify --json m.json; then
  check "named file, direction (-700,-1024,333)" m.json first-hit
fi

if ((failures > 0)); then
  echo "cli_raw_volume: $failures failure(s)" >&2
  exit 1
fi
echo "cli_raw_volume: all checks passed"
