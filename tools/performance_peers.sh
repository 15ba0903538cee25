#!/usr/bin/env bash
# The exact FR kernels (fr_slice, fr_bits) against the peers VolPack and OpenVDB, 1 thread
# (issue 17's targets): configs/performance_peers.json (c60, molecule, spheres, cloud 0.2 at
# 128^3-512^3 and the MRI head, 4 views) and configs/performance_peers_1024.json (spheres 1024^3,
# 2 views; 1 thread, grain 4096) and configs/performance_peers_threads.json (fr_bits on 1 and 2
# threads at 256^3 and 512^3, grains 4096 and 256, 3 rounds), then tools/performance_peers.py ->
# results/performance_peers.md. About 5 minutes on a 2-core machine. Needs a Release build with
# VolPack and OpenVDB found (setup.sh installs them).
# Usage: tools/performance_peers.sh [BUILD_DIR | --help]   (default build; FORCE=1 reruns every case)
set -euo pipefail
if [[ ${1:-} == -h || ${1:-} == --help ]]; then
  sed -n '2,/^# Usage/p' "$0" | sed 's/^# \{0,1\}//'
  exit 0
fi
cd "$(dirname "$0")/.."
B=${1:-build}
[ -x "$B/drc" ] || { echo "performance_peers: $B/drc not built (cmake --build $B)" >&2; exit 2; }
for k in volpack openvdb; do
  "$B/drc" list | grep -qw "$k" || { echo "performance_peers: $B/drc has no $k kernel (install its library, reconfigure)" >&2; exit 2; }
done
force=(); [ "${FORCE:-0}" = 1 ] && force=(--force)
for c in performance_peers performance_peers_1024 performance_peers_threads; do
  "$B/drc" run "configs/$c.json" "${force[@]}"
done
/usr/bin/python3 tools/performance_peers.py results
