#!/usr/bin/env bash
# Builds drc and runs the whole test suite twice: a Release build with warnings as errors, then an
# ASan+UBSan build. Exits non-zero on any failure. Usage: tools/run_tests.sh [--no-sanitize]
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
sanitize=1
[[ "${1:-}" == "--no-sanitize" ]] && sanitize=0

# With Open MPI installed (DRC_WITH_MPI=1 ./setup.sh) the Release build is also the MPI build:
# drc links MPI (it takes the MPI path only under mpirun) and ctest adds the mpi-labelled tests,
# so MPI costs no third build directory. Without mpicxx the build needs no MPI at all.
mpi=OFF
command -v mpicxx >/dev/null && mpi=ON
echo "== Release build, warnings as errors (DRC_MPI=$mpi) ==" >&2
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDRC_WERROR=ON -DDRC_MPI=$mpi >/dev/null
cmake --build build -j "$JOBS"
ctest --test-dir build --output-on-failure -j "$JOBS"

if ((sanitize)); then
  echo "== ASan+UBSan build ==" >&2
  # Warnings are errors in the Release build above; this build is for the runtime checks.
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDRC_SANITIZE=ON \
        -DDRC_BUILD_BENCH=OFF >/dev/null
  cmake --build build-asan -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j "$JOBS" -LE fuzz  # the fuzz targets are ASan builds already
fi
