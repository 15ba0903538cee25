#!/usr/bin/env bash
# The default look of drc render (issue 18) next to the previous one, on three subjects: the C60
# scene, a real protein (1PGP from Debian's autodock-test via Open Babel, as tools/pdb_montage.sh)
# and the brainsmall MRI head (VolPack's example, configs/volumes/brainsmall.nhdr). Columns:
# previous default (forward z-buffer normals, nearest-ray warp, Lambert), the new default
# (central normals, bilinear warp, Lambert, --fit), and the new default with Blinn-Phong and 2x2
# supersampling. Writes results/gallery.png (tools/gallery.py composes and labels it).
# Usage: tools/gallery.sh [BUILD_DIR] [OUT.png]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
OUT=${2:-results/gallery.png}
DRC=$BUILD/drc
[[ -x $DRC ]] || { echo "gallery: $DRC not built" >&2; exit 1; }
SRC=/usr/share/autodock/Tests/1pgp_rec.pdbqt
missing=()
dpkg-query -W -f='${Status}' autodock-test 2>/dev/null | grep -q "install ok installed" || missing+=(autodock-test)
command -v obabel >/dev/null || missing+=(openbabel)
dpkg-query -W -f='${Status}' libvolpack1-dev 2>/dev/null | grep -q "install ok installed" || missing+=(libvolpack1-dev)
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
obabel -ipdbqt "$SRC" -opdb -O "$work/1pgp.pdb" 2>/dev/null
OLD=(--normals forward --warp nearest)
NEW=(--fit)
PHONG=(--fit --shading phong --supersample 2)
render() {  # render NAME ARGS...: the three looks of one subject, 400x400
  local name=$1
  shift
  "$DRC" render "$@" --size 400 "${OLD[@]}" --out "$work/${name}_old.png"
  "$DRC" render "$@" --size 400 "${NEW[@]}" --out "$work/${name}_new.png"
  "$DRC" render "$@" --size 400 "${PHONG[@]}" --out "$work/${name}_phong.png"
}
render c60 --scene c60 --dims 128 --azimuth 30 --elevation 25 --kernel fr_slice
render protein --volume "$work/1pgp.pdb" --dims 160 --azimuth 30 --elevation 25 --kernel fr_slice
render head --volume configs/volumes/brainsmall.nhdr --threshold 40 --azimuth 200 --elevation 15 \
  --up 0,0,-1 --kernel fr_slice
/usr/bin/python3 tools/gallery.py "$work" "$OUT"
echo "gallery: wrote $OUT" >&2
