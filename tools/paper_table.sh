#!/usr/bin/env bash
# The main job: installs what is missing, builds drc, measures the seed paper's runtime table with
# the built-in scenes on this machine, renders the twelve-view montages (paper Fig. 3 and 4), and
# ends by comparing this machine's table with the committed reference run
# (results/paper_table_reference.json) case by case.
# Writes results/paper_table.{json,md}, results/molecule_montage.png, results/c60_montage.png, and
# results/voxel_cost.json (the cost per voxel of a strided FR walk and of a streamed scan,
# drc_bench voxel_cost/, bench/memory_bench.cpp), which the table's notes quote.
# A rerun resumes only cases measured here, at this commit, with this build (drc run says how many
# it reuses and why it measures the others); pass --force to measure every case again.
# Usage: tools/paper_table.sh [--force | --help]   (sweep ~3 min on 2 cores, plus setup, build)
set -euo pipefail
if [[ ${1:-} == -h || ${1:-} == --help ]]; then
  sed -n '2,/^# Usage/p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
if [[ $# -gt 1 || ( $# -eq 1 && $1 != --force ) ]]; then
  echo "paper_table: unknown argument '${*}' (usage: tools/paper_table.sh [--force | --help])" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
start=$SECONDS
./setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)" --target drc drc_bench
echo "paper_table.sh: load before the run: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores" >&2
measure_start=$SECONDS
./build/drc run configs/paper_table.json "$@"
measured=$((SECONDS - measure_start))
./build/bench/drc_bench --benchmark_filter='^voxel_cost/' --benchmark_repetitions=5 \
  --benchmark_out=results/voxel_cost.json.tmp --benchmark_out_format=json >&2
mv results/voxel_cost.json.tmp results/voxel_cost.json
./build/drc montage --scene molecule --dims 128 --views paper12 --size 200 --out results/molecule_montage.png
./build/drc montage --scene c60 --dims 128 --views paper12 --size 200 --out results/c60_montage.png
/usr/bin/python3 tools/paper_table.py results/paper_table.json results/paper_table.md
echo "paper_table.sh: the sweep took ${measured} s, the main job $((SECONDS - start)) s;" \
  "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
echo
echo "## This machine's run (B, results/paper_table.json) against the committed reference (A, results/paper_table_reference.json)"
echo
./build/drc compare results/paper_table_reference.json results/paper_table.json
