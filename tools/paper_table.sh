#!/usr/bin/env bash
# The main job: installs what is missing, builds drc, reproduces the seed paper's runtime table with
# the built-in scenes, and renders the twelve-view montages (paper Fig. 3 and 4).
# Writes results/paper_table.{json,md}, results/molecule_montage.png, results/c60_montage.png.
# A rerun resumes; pass --force to rerun every case.
set -euo pipefail
cd "$(dirname "$0")/.."
./setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)" --target drc
./build/drc run configs/paper_table.json "$@"
./build/drc montage --scene molecule --dims 128 --views paper12 --size 200 --out results/molecule_montage.png
./build/drc montage --scene c60 --dims 128 --views paper12 --size 200 --out results/c60_montage.png
/usr/bin/python3 tools/paper_table.py results/paper_table.json results/paper_table.md
