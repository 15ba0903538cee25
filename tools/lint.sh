#!/usr/bin/env bash
# Style, enforced (run by tools/run_tests.sh, so by .ci/run): clang-format over every tracked
# .cpp/.hpp (a file that `clang-format` would change fails), then clang-tidy with .clang-tidy's
# checks, warnings as errors, over the translation units of kernels/ and harness/ (every room:
# ~3.5 min on 2 cores); tools/, tests/ and bench/ are held to the compiler's -Werror only, to keep
# CI short (clang-tidy parses each unit again, ~4-16 s of CPU each). TIDY_SCOPE='...' narrows or
# widens it (git pathspecs, e.g. 'harness/render/*.cpp').
# Usage: tools/lint.sh [BUILD_DIR] (default build; it needs BUILD_DIR/compile_commands.json).
# LINT_TIDY=0 skips clang-tidy.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
JOBS=${JOBS:-$(nproc)}

echo "== clang-format --dry-run -Werror (every tracked .cpp/.hpp) ==" >&2
git ls-files -z '*.cpp' '*.hpp' | xargs -0 clang-format --dry-run -Werror

if [[ "${LINT_TIDY:-1}" != 0 ]]; then
  [[ -f "$BUILD/compile_commands.json" ]] || { echo "lint: no $BUILD/compile_commands.json" >&2; exit 1; }
  echo "== clang-tidy (.clang-tidy, ${TIDY_SCOPE:-harness kernels}, $JOBS jobs) ==" >&2
  # Only the units this build compiles (optional kernels such as volpack need their library).
  units=()
  while IFS= read -r f; do
    grep -q "\"file\": \"$PWD/$f\"" "$BUILD/compile_commands.json" && units+=("$f")
  done < <(git ls-files ${TIDY_SCOPE:-'harness/*.cpp' 'kernels/*.cpp'})
  printf '%s\0' "${units[@]}" |
    xargs -0 -n 2 -P "$JOBS" clang-tidy -p "$BUILD" --quiet --warnings-as-errors='*' \
      --extra-arg=-Wno-unknown-warning-option  # the build's g++-only warning flags
fi
echo "lint: clean" >&2
