#!/usr/bin/env bash
# `drc render --ray K1,K2` prints the ray's voxels: one line per voxel, as many as the ray's span,
# each the spec's voxel (x, F1(x) - k1, F2(x) - k2) in normalized coordinates with its original
# voxel, remainders (a*x + c) mod w and depth, recomputed here in Python from fr-lines.md §1-3 by
# brute force over x (not from ray_span). A ray of the rectangle that misses prints no voxel.
# Usage: cli_print_ray.sh /path/to/drc. Exits 77 (ctest: skipped) without /usr/bin/python3.
set -u
DRC=${1:?usage: cli_print_ray.sh /path/to/drc}
[[ -x $DRC ]] || { echo "FAIL: drc binary '$DRC' is not executable" >&2; exit 1; }
DRC=$(cd "$(dirname "$DRC")" && pwd)/$(basename "$DRC")  # absolute: the script changes directory
PY=/usr/bin/python3
if ! [[ -x $PY ]]; then
  echo "SKIP cli_print_ray: $PY is not available"
  exit 77
fi
exec "$PY" - "$DRC" <<'PYEOF'
import re, subprocess, sys

drc = sys.argv[1]
LINE = re.compile(r"^\s*(-?\d+)\s+(-?\d+)\s+(-?\d+)\s+(\d+)\s+(\d+)\s+\((-?\d+),(-?\d+),(-?\d+)\)\s+\S+\s+(-?\d+)\s*$")
failures = 0

def spec_ray(dims, d, k1, k2):
    """Voxels of ray (k1, k2) inside the box, by brute force over x (fr-lines.md §1-3)."""
    mx = max(abs(v) for v in d)
    M = [i for i in range(3) if abs(d[i]) == mx][0]
    Y, Z = [i for i in range(3) if i != M]
    w, a1, a2 = abs(d[M]), abs(d[Y]), abs(d[Z])
    c = w // 2
    X, YD, ZD = dims[M], dims[Y], dims[Z]
    out = []
    for x in range(X):
        y, z = (a1 * x + c) // w - k1, (a2 * x + c) // w - k2
        if 0 <= y < YD and 0 <= z < ZD:
            q = {M: x, Y: y, Z: z}
            p = tuple(q[i] if d[i] >= 0 else dims[i] - 1 - q[i] for i in range(3))
            depth = (w * x + a1 * y + a2 * z + c) // w
            out.append((x, y, z, (a1 * x + c) % w, (a2 * x + c) % w) + p + (depth,))
    rect = ((c // w) - (YD - 1), (a1 * (X - 1) + c) // w, (c // w) - (ZD - 1), (a2 * (X - 1) + c) // w)
    return out, rect

def check(dims, d):
    global failures
    _, (k1lo, k1hi, k2lo, k2hi) = spec_ray(dims, d, 0, 0)
    rays = {(k1, k2): spec_ray(dims, d, k1, k2)[0]
            for k1 in range(k1lo, k1hi + 1) for k2 in range(k2lo, k2hi + 1)}
    by_len = sorted(rays, key=lambda k: (len(rays[k]), k))
    chosen = {by_len[-1], (k1lo, k2lo), (k1hi, k2hi), (k1lo, k2hi), (k1hi, k2lo)}
    non_empty = [k for k in by_len if rays[k]]
    chosen.add(non_empty[0])                  # a shortest non-empty ray
    chosen.add(non_empty[len(non_empty) // 2])
    empty = [k for k in by_len if not rays[k]]
    if empty:
        chosen.add(empty[len(empty) // 2])    # a ray of the rectangle that misses the volume
    for k1, k2 in sorted(chosen):
        expected = rays[(k1, k2)]
        cmd = [drc, "render", "--scene", "c60", "--dims", ",".join(map(str, dims)),
               "--dir", ",".join(map(str, d)), "--ray", f"{k1},{k2}"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        where = f"dims {dims} dir {tuple(d)} ray ({k1},{k2})"
        got = [tuple(int(g) for g in m.groups()) for m in map(LINE.match, r.stdout.splitlines()) if m]
        problems = []
        if r.returncode != 0:
            problems.append(f"exit status {r.returncode}: {r.stderr.strip()}")
        if len(got) != len(expected):
            problems.append(f"{len(got)} voxel lines, span length {len(expected)}")
        elif got != expected:
            bad = next(i for i in range(len(got)) if got[i] != expected[i])
            problems.append(f"voxel line {bad}: got {got[bad]}, expected {expected[bad]}")
        if expected and f"({len(expected)} voxels)" not in r.stdout:
            problems.append(f"no '({len(expected)} voxels)' summary")
        if not expected and "misses the volume" not in r.stdout:
            problems.append("an empty ray should say it misses the volume")
        if problems:
            failures += 1
            print(f"FAIL {where}: " + "; ".join(problems), file=sys.stderr)
            print("  " + " ".join(cmd), file=sys.stderr)
        else:
            print(f"ok   {where}: {len(got)} voxel lines")

for dims, d in [((20, 24, 28), (3, -2, 5)),
                ((17, 9, 30), (-1048576, 1048573, 7)),
                ((1, 12, 12), (0, -4, 9)),
                ((16, 16, 1), (5, 5, 5)),
                ((9, 21, 4), (1, 0, 0))]:
    check(dims, d)
if failures:
    print(f"cli_print_ray: {failures} failure(s)", file=sys.stderr)
    sys.exit(1)
print("cli_print_ray: all rays printed as the spec predicts")
PYEOF
