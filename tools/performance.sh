#!/usr/bin/env bash
# The performance run (README Performance), about 20-30 minutes on a 2-core machine:
#   the read bound (drc_bench bandwidth/: vector loads, 1 and 2 threads, L2/L3/DRAM sizes), the
#   sweeps configs/performance*.json
#   (every kernel but raymarch at 64^3, 128^3 and the real scan; the same but dda_f64 at 256^3;
#   fr_slice, full_scan and volpack at 512^3; fr_slice and volpack at 1024^3; fr_slice and
#   full_scan at three tile sizes; fr_slice with and without empty-space skipping beside volpack),
#   then tools/performance.py -> results/performance.md and plots.
# Usage: tools/performance.sh [BUILD_DIR | --help]   (default build; needs drc and drc_bench
#   built, Release). Reruns skip finished cases (drc run resumes); pass FORCE=1 to rerun everything.
set -euo pipefail
if [[ ${1:-} == -h || ${1:-} == --help ]]; then
  sed -n '2,/^#   built, Release/p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
if [[ $# -gt 1 || ${1:-} == -* ]]; then
  echo "performance: unknown argument '${*}' (usage: tools/performance.sh [BUILD_DIR | --help])" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
B=${1:-build}
for exe in "$B/drc" "$B/bench/drc_bench"; do
  [ -x "$exe" ] || { echo "performance: $exe not built (cmake --build $B)" >&2; exit 2; }
done
force=(); [ "${FORCE:-0}" = 1 ] && force=(--force)
loadavg() { cut -d' ' -f1-3 /proc/loadavg; }
before=$(loadavg)
"$B/bench/drc_bench" --benchmark_filter='^bandwidth/' --benchmark_repetitions=5 \
  --benchmark_out=results/performance_bandwidth.json.tmp --benchmark_out_format=json >&2
mv results/performance_bandwidth.json.tmp results/performance_bandwidth.json
for c in performance performance_256 performance_512 performance_1024 performance_grain performance_skip; do
  "$B/drc" run "configs/$c.json" "${force[@]}"
done
after=$(loadavg)
printf '{"loadavg_before": "%s", "loadavg_after": "%s", "nproc": %s}\n' "$before" "$after" "$(nproc)" \
  > results/performance_machine.json
/usr/bin/python3 tools/performance.py results
