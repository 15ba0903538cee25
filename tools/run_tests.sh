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
# ccache (when installed) lets the mutation subset below rebuild its scratch copy of the tree
# from this build's objects; paths under the repository hash alike in both trees.
launcher=()
if command -v ccache >/dev/null; then
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
echo "== Release build, warnings as errors (DRC_MPI=$mpi) ==" >&2
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DDRC_WERROR=ON -DDRC_MPI=$mpi "${launcher[@]}" >/dev/null
cmake --build build -j "$JOBS"
# Style: a formatting diff in any tracked .cpp/.hpp, or a clang-tidy finding, fails the run.
echo "== Style: clang-format, clang-tidy (tools/lint.sh) ==" >&2
tools/lint.sh build
ctest --test-dir build --output-on-failure -j "$JOBS"

# Tests that catch bugs (mutation tests): the fast subset of tools/mutants.json, each mutant planted in
# a scratch copy of the tree (build-mutants/), rebuilt and run against its tests; one survivor
# fails the run. The whole list: /usr/bin/python3 tools/mutants.py (README, results/mutants.md).
echo "== Mutation testing, fast subset ==" >&2
/usr/bin/python3 tools/mutants.py --subset fast --jobs "$JOBS"

if ((sanitize)); then
  echo "== ASan+UBSan build ==" >&2
  # Warnings are errors in the Release build above; this build is for the runtime checks.
  # No Python module here: an ASan extension would need libasan preloaded into the interpreter.
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDRC_SANITIZE=ON -DDRC_PYTHON=OFF \
        -DDRC_BUILD_BENCH=OFF >/dev/null
  cmake --build build-asan -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j "$JOBS" -LE fuzz  # the fuzz targets are ASan builds already
fi
