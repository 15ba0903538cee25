#!/usr/bin/env bash
# The README's config key list is `drc run --explain`'s, which prints the one axis table of
# harness/experiment/config.cpp: a key added, renamed or re-documented there and not in the README
# fails here. Usage: readme_keys.sh DRC_BINARY README.md
set -euo pipefail
DRC=$1
README=$2
readme_block() {
  awk '/^<!-- keys: drc run --explain -->$/ {on = 1; next}
       on == 1 && /^```/ {on = 2; next}
       on == 2 && /^```/ {exit}
       on == 2 {print}' "$README"
}
if ! diff <(readme_block) <("$DRC" run --explain); then
  echo "readme_keys: README.md's key list differs from 'drc run --explain' (regenerate the block)"
  exit 1
fi
echo "readme_keys: README.md's key list is drc run --explain's"
