#!/usr/bin/env bash
# Installs the Debian packages drc needs, only those missing. Safe to rerun.
set -euo pipefail
PKGS=(g++ cmake make pkg-config libtbb-dev libbenchmark-dev nlohmann-json3-dev libfmt-dev
      libgtest-dev libgmock-dev libcli11-dev libpng-dev zlib1g-dev libgmp-dev
      python3-matplotlib python3-numpy python3-scipy python3-jsonschema
      clang teem-apps nifti-bin openbabel python3-nibabel
      libvolpack1-dev   # libvolpack1-dev: the optional peer kernel volpack
      libopenvdb-dev    # libopenvdb-dev: the optional peer kernel openvdb and .vdb volumes
      libopenexr-dev    # optional: .exr images
      libgdcm-dev       # optional: DICOM series
      ccache            # ccache: tools/mutants.py's scratch builds reuse the Release objects
      pybind11-dev python3-dev python3-pandas time)  # the Python module (python/), pandas for drc.results.frame; time: tests/cli/bad_input.sh
# Optional: Open MPI for the sort-last renderer (cmake -DDRC_MPI=ON); DRC_WITH_MPI=1 ./setup.sh.
# The default build needs no MPI.
if [[ "${DRC_WITH_MPI:-0}" == 1 ]]; then PKGS+=(libopenmpi-dev openmpi-bin); fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
