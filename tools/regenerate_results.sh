#!/usr/bin/env bash
# Regenerates the committed results at one commit, from a clean tree, with the commands the README
# names for each file, one after the other (never two timed runs at once), and logs where and when
# each step ran in results/regenerate_log.md (commit, start, seconds, load before and after).
#
#   tools/regenerate_results.sh            # every step (about 70 min on the 2-core VM)
#   tools/regenerate_results.sh --list     # the steps and what each writes
#   tools/regenerate_results.sh --only paper_table,peers
#
# Refuses a dirty tree (files outside results/ changed or untracked): a result must come from the
# commit it names. Every timed step measures again (--force / FORCE=1); a step that fails stops the
# run with its name, and the log keeps the steps that finished. Not regenerated here, on purpose:
# results/paper_table_reference.json (the reference run, replaced deliberately), results/mutants.md
# (a test report, not a measurement: tools/mutants.py, over an hour) and the caffeine montages
# (pictures of configs/datasets.json's molecule, no timings).
set -euo pipefail
cd "$(dirname "$0")/.."

usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
steps_all=(paper_table runtime_dims accuracy hard_cases datasets effects effects_bench performance
  peers pictures)
describe() {
  case $1 in
    paper_table) echo "tools/paper_table.sh --force: paper_table.{json,md}, voxel_cost.json, c60/molecule montages" ;;
    runtime_dims) echo "drc run configs/runtime_dims.json + plot_runtime.py: runtime_dims.json, runtime_dims_*.png" ;;
    accuracy) echo "drc run configs/accuracy{,_resolution}.json + accuracy.py: accuracy*.{json,md,png}, accuracy_images/" ;;
    hard_cases) echo "drc hardcases: hard_cases.{json,md}" ;;
    datasets) echo "drc run configs/datasets.json + drc table: datasets.{json,md}, datasets/" ;;
    effects) echo "drc run configs/effects.json + effects_montage.py: effects.json, effects/, effects_montage.png" ;;
    effects_bench) echo "tools/effects_bench.sh: effects_bench.{json,md}" ;;
    performance) echo "FORCE=1 tools/performance.sh: performance*.{json,md}, performance_*.png" ;;
    peers) echo "FORCE=1 tools/performance_peers.sh: performance_peers{,_1024,_threads}.json, performance_peers.md" ;;
    pictures) echo "pdb_montage.sh, gallery.sh, python_example.py: pdb_1pgp_montage.png, gallery.png, python_example.png" ;;
    *) return 1 ;;
  esac
}

steps=("${steps_all[@]}")
while (($#)); do
  case $1 in
    -h | --help) usage; exit 0 ;;
    --list) for s in "${steps_all[@]}"; do printf '%-14s %s\n' "$s" "$(describe "$s")"; done; exit 0 ;;
    --only)
      [[ $# -ge 2 ]] || { echo "regenerate_results: --only needs STEP[,STEP...]" >&2; exit 2; }
      IFS=, read -r -a steps <<<"$2"
      for s in "${steps[@]}"; do
        describe "$s" >/dev/null || { echo "regenerate_results: unknown step '$s' (--list)" >&2; exit 2; }
      done
      shift 2 ;;
    *) echo "regenerate_results: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done

dirty=$(git status --porcelain -- . ':!results')
if [[ -n $dirty ]]; then
  echo "regenerate_results: the tree has changes outside results/ (commit or stash them first):" >&2
  echo "$dirty" | head -5 >&2
  exit 1
fi
commit=$(git rev-parse HEAD)

./setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)"
B=build
loadavg() { cut -d' ' -f1-3 /proc/loadavg; }
now() { date -u +%Y-%m-%dT%H:%M:%SZ; }

datasets_md() {  # results/datasets.md from results/datasets.json: what ran, where, then the tables
  local tmp
  tmp=$(mktemp results/.datasets.XXXXXX.md)
  {
    echo "# datasets: every kernel on several datasets at two sizes"
    echo
    echo "Made by \`drc run configs/datasets.json\` (\`tools/regenerate_results.sh --only datasets\`) at"
    echo "commit ${commit:0:7}, $(now), $(nproc) cores, load $1 before and $(loadavg) after; results in"
    echo "\`results/datasets.json\` (every record names its context), one shaded PNG per case in"
    echo "\`results/datasets/\`, tables by \`drc table\`. Scenes, views and kernels: configs/datasets.json"
    echo "(generators, c60, caffeine from a PDB file at 64^3 and 128^3, a NIfTI file resampled to 64^3 and"
    echo "128^3); all threads; 3 timed repetitions each; every case passed the shared verifier."
    echo "Compare kernels within a row; the machine is shared, so absolute times move between runs."
    echo
    echo "## Median frame time (ms) by scene, median over the views and both sizes (IQR over them)"
    echo
    "$B/drc" table results/datasets.json --rows scene --cols kernel
    echo
    echo "## Median frame time (ms) by dims, median over scenes and views"
    echo
    "$B/drc" table results/datasets.json --rows kernel --cols dims
  } >"$tmp"
  mv "$tmp" results/datasets.md
}

run_step() {
  case $1 in
    paper_table) tools/paper_table.sh --force ;;
    runtime_dims)
      "$B/drc" run configs/runtime_dims.json --force
      /usr/bin/python3 tools/plot_runtime.py results/runtime_dims.json results/runtime_dims ;;
    accuracy)
      "$B/drc" run configs/accuracy.json --force --quiet
      "$B/drc" run configs/accuracy_resolution.json --force --quiet
      /usr/bin/python3 tools/accuracy.py ;;
    hard_cases) "$B/drc" hardcases --out results/hard_cases.json --markdown results/hard_cases.md --quiet ;;
    datasets)
      local before
      before=$(loadavg)
      "$B/drc" run configs/datasets.json --force
      datasets_md "$before" ;;
    effects)
      "$B/drc" run configs/effects.json --force
      /usr/bin/python3 tools/effects_montage.py ;;
    effects_bench) tools/effects_bench.sh "$B" ;;
    performance) FORCE=1 tools/performance.sh "$B" ;;
    peers) FORCE=1 tools/performance_peers.sh "$B" ;;
    pictures)
      tools/pdb_montage.sh "$B"
      tools/gallery.sh "$B"
      PYTHONPATH=$B/python /usr/bin/python3 tools/python_example.py --out results/python_example.png ;;
  esac
}

log=results/regenerate_log.md
if [[ ! -f $log || ${#steps[@]} -eq ${#steps_all[@]} ]]; then
  {
    echo "# Regenerated results: where and when each step ran"
    echo
    echo "Written by \`tools/regenerate_results.sh\`; a step run again with \`--only\` appends its row."
    echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')."
    echo
    echo "| step | commit | start (UTC) | seconds | load before | load after |"
    echo "|---|---|---|---:|---|---|"
  } >"$log.tmp"
  mv "$log.tmp" "$log"
fi
total_start=$SECONDS
i=0
for s in "${steps[@]}"; do
  i=$((i + 1))
  start=$(now) before=$(loadavg) t0=$SECONDS
  echo "regenerate_results: [$i/${#steps[@]}] $s: $(describe "$s") (load $before)" >&2
  if ! run_step "$s"; then
    echo "regenerate_results: step $s failed; the steps before it are logged in $log" >&2
    exit 1
  fi
  [[ $(git rev-parse HEAD) == "$commit" ]] || { echo "regenerate_results: HEAD moved during the run" >&2; exit 1; }
  echo "| $s | ${commit:0:7} | $start | $((SECONDS - t0)) | $before | $(loadavg) |" >>"$log"
  echo "regenerate_results: [$i/${#steps[@]}] $s done in $((SECONDS - t0)) s" \
    "(total $((SECONDS - total_start)) s)" >&2
done
echo "regenerate_results: ${#steps[@]} steps in $((SECONDS - total_start)) s at ${commit:0:7}; log in $log" >&2
