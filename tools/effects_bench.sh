#!/usr/bin/env bash
# What a stage costs when it runs and that it costs nothing when it does not: runs the
# effects/ benchmarks of bench/effects_bench.cpp (fr_ray at 1 thread, stages on and off, randomly
# interleaved) into results/effects_bench.json and summarizes them as results/effects_bench.md.
# Usage: tools/effects_bench.sh [BUILD_DIR]   (default build; needs build/bench/drc_bench)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
BENCH=$BUILD/bench/drc_bench
[[ -x $BENCH ]] || { echo "effects_bench: $BENCH not built (cmake --build $BUILD --target drc_bench)" >&2; exit 1; }
tmp=$(mktemp results/.effects_bench.XXXXXX.json)
trap 'rm -f "$tmp"' EXIT
"$BENCH" --benchmark_filter='^effects/' --benchmark_enable_random_interleaving=true \
  --benchmark_out="$tmp" --benchmark_out_format=json
/usr/bin/python3 - "$tmp" results/effects_bench.md <<'PY'
import json, re, sys
d = json.load(open(sys.argv[1]))
rows = {}
for b in d["benchmarks"]:
    if b.get("aggregate_name") not in ("median", "min"):
        continue
    m = re.match(r"effects/(\w+)/(\d+)/fr_ray/(frame|stages)/(.+?)/repeats", b["name"])
    if not m:
        continue
    scene, n, what, stages = m.groups()
    rows.setdefault((scene, int(n), what), {})[(stages, b["aggregate_name"])] = b["cpu_time"]
ctx = d["context"]
out = ["# Effects on demand: what a stage costs", "",
       "Regenerate with `tools/effects_bench.sh` (bench/effects_bench.cpp). fr_ray, 1 thread, direction "
       "(-1000, 600, 300), the default screen (one pixel per voxel of the diagonal); CPU ms per frame, "
       "min and median of 9 randomly interleaved repetitions. *frame* = cast + the stages asked for "
       "(as `drc render` times it), *stages* = the image stages alone on a fixed cast. "
       "`none` = first hit with no normals and no shading (the warp only).", "",
       f"Machine: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
       f"load average {ctx.get('load_avg', '?')}, {ctx.get('date', '?')} (shared and noisy: compare the ratios); "
       f"commit {ctx.get('drc_git_commit', '?')[:10]}{' (dirty)' if ctx.get('drc_git_dirty') == 'true' else ''}, "
       f"drc {ctx.get('drc_build_type', '?')} build.", "",
       "| scene | dims | timed | normals + lambert | normals only | none | mip + grey | xray + grey | lambert on / off |",
       "|---|---:|---|---:|---:|---:|---:|---:|---:|"]
for (scene, n, what), v in sorted(rows.items()):
    def cell(s):
        return f"{v.get((s, 'min'), float('nan')):.3f} / {v.get((s, 'median'), float('nan')):.3f}"
    ratio = v[("first_hit/normals+lambert", "min")] / v[("first_hit/none", "min")]
    out.append(f"| {scene} | {n}^3 | {what} | {cell('first_hit/normals+lambert')} | {cell('first_hit/normals')} | "
               f"{cell('first_hit/none')} | {cell('mip/grey')} | {cell('xray/grey')} | {ratio:.2f}x |")
out += ["", "Cells are min / median CPU ms. The last column is normals + Lambert over none, on the minima."]
open(sys.argv[2], "w").write("\n".join(out) + "\n")
print("wrote", sys.argv[2])
PY
mv "$tmp" results/effects_bench.json
trap - EXIT
echo "wrote results/effects_bench.json"
