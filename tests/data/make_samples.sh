#!/usr/bin/env bash
# Regenerates the sample files of tests/data with tools drc did not write, all Debian packages:
# numpy (python3-numpy) for the raw bytes, teem's unu (teem-apps) for NRRD, nibabel
# (python3-nibabel) and nifti_tool (nifti-bin) for NIfTI-1, Open Babel (openbabel) for PDB and XYZ.
# tests/loaders_test.cpp checks the files against the formulas below, so keep them in step.
#   A(x,y,z) = x + 10 y + 100 z - 50          int16, 5x4x3
#   B(x,y,z) = 3 x + 7 y + 11 z               uint8, 6x5x4
#   C(x,y,z) = 0.25 x - 1.5 y + 2 z + 0.125   float32 / float64
# Usage: tests/data/make_samples.sh (run from anywhere; writes next to itself).
set -euo pipefail
cd "$(dirname "$0")"
PY=/usr/bin/python3
UNU=teem-unu
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$PY" - "$tmp" <<'PYEOF'
import sys, numpy as np
t = sys.argv[1]
def grid(nx, ny, nz):
    z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    return x, y, z
x, y, z = grid(5, 4, 3); (x + 10 * y + 100 * z - 50).astype("<i2").tofile(f"{t}/a.raw")
x, y, z = grid(6, 5, 4); (3 * x + 7 * y + 11 * z).astype("u1").tofile(f"{t}/b.raw")
x, y, z = grid(3, 3, 2); (0.25 * x - 1.5 * y + 2 * z + 0.125).astype("<f4").tofile(f"{t}/c3.raw")
x, y, z = grid(4, 3, 2); (0.25 * x - 1.5 * y + 2 * z + 0.125).astype("<f8").tofile(f"{t}/c4.raw")
PYEOF

# NRRD: attached gzip big-endian int16 with spacings; detached raw uint8 with space directions;
# attached ASCII float; attached raw double.
$UNU make -i "$tmp/a.raw" -t short -s 5 4 3 -en little -sp 0.5 1 2 | \
  $UNU save -f nrrd -e gzip -en big -o unu_int16_gzip_big.nrrd
$UNU make -h -i nrrd_uint8_detached.raw -t uchar -s 6 5 4 -spc RAS \
  -dirs "(0.5,0,0) (0,0.75,0) (0,0,1.25)" -orig "(10,20,30)" -o nrrd_uint8_detached.nhdr
cp "$tmp/b.raw" nrrd_uint8_detached.raw
$UNU make -i "$tmp/c3.raw" -t float -s 3 3 2 -en little | $UNU save -f nrrd -e ascii -o unu_float_text.nrrd
$UNU make -i "$tmp/c4.raw" -t double -s 4 3 2 -en little | $UNU save -f nrrd -e raw -o unu_double_raw.nrrd

# NIfTI-1: nibabel writes little-endian files; nifti_tool swaps one to big-endian.
"$PY" - "$tmp" <<'PYEOF'
import sys, numpy as np, nibabel as nib
t = sys.argv[1]
a = np.fromfile(f"{t}/a.raw", dtype="<i2").reshape(3, 4, 5).transpose(2, 1, 0)  # to (x, y, z)
img = nib.Nifti1Image(a, np.diag([0.8, 0.9, 1.5, 1.0]))
img.header.set_xyzt_units("mm")
img.header.set_slope_inter(2.0, -10.0)
img.to_filename("nibabel_int16_scaled.nii.gz")
b = np.fromfile(f"{t}/b.raw", dtype="u1").reshape(4, 5, 6).transpose(2, 1, 0)
img = nib.Nifti1Image(b, np.diag([1.0, 2.0, 3.0, 1.0]))
img.header.set_xyzt_units("mm")
img.to_filename("nibabel_uint8.nii")
c = np.fromfile(f"{t}/c3.raw", dtype="<f4").reshape(2, 3, 3).transpose(2, 1, 0)
hdr = nib.Nifti1Header(endianness=">")
img = nib.Nifti1Image(c.astype(">f4"), np.diag([0.5, 0.5, 0.5, 1.0]), header=hdr)
img.to_filename("nibabel_float32_big.nii")
nib.Nifti1Image(c, np.eye(4)).to_filename(f"{t}/c_le.nii")
PYEOF
# nifti_tool 3.0.1's -swap_as_nifti swaps every header field but vox_offset: a real-world broken
# file, kept as a bad input that must be refused cleanly.
nifti_tool -swap_as_nifti -infiles "$tmp/c_le.nii" -prefix nifti_tool_swapped_bad_offset.nii >/dev/null

# Molecules: Open Babel's 3-D coordinates for caffeine (generated, not a PDB entry).
obabel -:"CN1C=NC2=C1C(=O)N(C(=O)N2C)C caffeine" --gen3d -O obabel_caffeine.pdb 2>/dev/null
obabel obabel_caffeine.pdb -O obabel_caffeine.xyz 2>/dev/null
ls -l
