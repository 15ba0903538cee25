#!/usr/bin/env bash
# A molecule from a real PDB entry rendered by drc: 1PGP, 6-phosphogluconate
# dehydrogenase from sheep liver (Adams et al., 1994), 8964 atoms with hydrogens. No network
# beyond Debian: the coordinates come from Debian's autodock-test package (AutoDock's receptor
# file 1pgp_rec.pdbqt, taken from the PDB entry), converted to PDB by Open Babel (a tool drc did
# not write), voxelized by drc's PDB loader (van der Waals spheres by element) and rendered in
# the twelve paper12 views. Installs autodock-test and openbabel when missing.
# Usage: tools/pdb_montage.sh [BUILD_DIR] [OUT.png]   (default build, results/pdb_1pgp_montage.png)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
OUT=${2:-results/pdb_1pgp_montage.png}
SRC=/usr/share/autodock/Tests/1pgp_rec.pdbqt
[[ -x $BUILD/drc ]] || { echo "pdb_montage: $BUILD/drc not built" >&2; exit 1; }
missing=()
dpkg-query -W -f='${Status}' autodock-test 2>/dev/null | grep -q "install ok installed" || missing+=(autodock-test)
command -v obabel >/dev/null || missing+=(openbabel)
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
[[ -s $SRC ]] || { echo "pdb_montage: $SRC missing after installing autodock-test" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
obabel -ipdbqt "$SRC" -opdb -O "$work/1pgp.pdb" 2>"$work/obabel.log" || { cat "$work/obabel.log" >&2; exit 1; }
atoms=$(grep -c '^ATOM\|^HETATM' "$work/1pgp.pdb")
echo "pdb_montage: 1PGP, $atoms atoms (Open Babel: $(tr -d '\n' <"$work/obabel.log"))" >&2
"$BUILD/drc" montage --volume "$work/1pgp.pdb" --dims 192 --kernel fr_slice --out "$OUT"
