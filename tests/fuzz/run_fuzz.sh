#!/usr/bin/env bash
# Builds the libFuzzer targets with clang++ in their own build dir and runs each for a bounded
# time on the committed seeds (tests/fuzz/corpus/<target>); new inputs go to the build dir, so the
# committed corpus stays small. Exits 1 on any crash, leak or timeout (the input is kept in
# <build>/artifacts/<target>/: fix the bug, then add the input to the committed corpus), 77 when
# clang++ is missing (ctest: skipped).
# Usage: tests/fuzz/run_fuzz.sh [SECONDS_PER_TARGET]   (default 12: about a minute and a half for all seven)
# Env: DRC_FUZZ_BUILD (default <repo>/build-fuzz), JOBS (default 2).
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${DRC_FUZZ_BUILD:-$ROOT/build-fuzz}
SECONDS_PER_TARGET=${1:-12}
TARGETS=(nrrd nifti pdb xyz gzip results config)
CXX_CLANG=$(command -v clang++ || true)
if [[ -z $CXX_CLANG ]]; then
  echo "SKIP run_fuzz: clang++ not found (setup.sh installs clang)"
  exit 77
fi
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_CXX_COMPILER="$CXX_CLANG" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DDRC_FUZZ=ON -DDRC_BUILD_TESTS=OFF -DDRC_BUILD_BENCH=OFF -DDRC_NATIVE=OFF >"$BUILD.cmake.log" 2>&1 ||
  { cat "$BUILD.cmake.log"; exit 1; }
cmake --build "$BUILD" -j "${JOBS:-2}" --target "${TARGETS[@]/#/fuzz_}" >"$BUILD.build.log" 2>&1 ||
  { tail -40 "$BUILD.build.log"; exit 1; }
failed=0
for t in "${TARGETS[@]}"; do
  mkdir -p "$BUILD/corpus/$t" "$BUILD/artifacts/$t"
  log="$BUILD/fuzz_$t.log"
  if "$BUILD/tests/fuzz/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 \
      -max_len=8192 -print_final_stats=1 -artifact_prefix="$BUILD/artifacts/$t/" \
      "$BUILD/corpus/$t" "$ROOT/tests/fuzz/corpus/$t" >"$log" 2>&1; then
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
    echo "fuzz_$t: ok, ${execs:-?} executions, $cov"
  else
    echo "fuzz_$t: FAILED (input in $BUILD/artifacts/$t/)"
    grep -m1 -A12 -E 'ERROR: |runtime error|deadly signal' "$log" || tail -20 "$log"
    failed=1
  fi
done
exit $failed
