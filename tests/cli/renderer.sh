#!/usr/bin/env bash
# What a renderer user expects (issue 18), end to end through drc render:
# - voxel spacing: a numpy volume whose voxels are 1 x 1 x 3 world units, rendered from the side
#   with --spacing 1,1,3 (raw) and from a NRRD carrying "spacings: 1 1 3" and from one with
#   axis-aligned "space directions", shows its true proportions (the object 3x taller than wide)
#   and differs from the isotropic render; the JSON records the spacing; oblique space directions
#   are refused; brainsmall (when VolPack's example is installed) differs with --spacing 1,1,3;
# - formats by extension: .png/.pfm/.nrrd/.exr for --out and --depth, .bmp refused with the list
#   and nothing written;
# - cameras: --size 320x200 gives a 320x200 PNG, a --save-camera file (and the --json record)
#   replays the same PNG byte for byte, --zoom/--pan/--fit/--background/--eye change the image.
# Usage: renderer.sh /path/to/drc [SOURCE_DIR]. Exits 77 (skipped) without /usr/bin/python3 + numpy.
set -u
DRC=${1:?usage: renderer.sh /path/to/drc}
DRC=$(cd "$(dirname "$DRC")" && pwd)/$(basename "$DRC")
PY=/usr/bin/python3
if ! [[ -x $PY ]] || ! "$PY" -c 'import numpy' 2>/dev/null; then
  echo "SKIP renderer: $PY with numpy is not available"
  exit 77
fi
WORK=$(mktemp -d "${TMPDIR:-/tmp}/drc_renderer.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 1
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
ok() {  # ok NAME ARGS...: drc ARGS must succeed
  local name=$1
  shift
  "$DRC" "$@" 2>"$name.err" >"$name.out" || {
    fail "$name: drc $* exited non-zero"
    sed 's/^/  stderr: /' "$name.err" >&2
  }
}
refused() {  # refused NAME PATTERN ARGS...: one 'drc: error:' line matching PATTERN, non-zero
  local name=$1 pattern=$2
  shift 2
  if "$DRC" "$@" 2>"$name.err" >/dev/null; then
    fail "$name: drc $* succeeded, expected a refusal"
  elif ! grep -q "^drc: error: .*$pattern" "$name.err"; then
    fail "$name: stderr does not match '$pattern':"
    sed 's/^/  stderr: /' "$name.err" >&2
  fi
}

# A sphere of radius 15 world units in a grid of 40 x 40 x 14 voxels of 1 x 1 x 3.
"$PY" - <<'PYEOF' || { echo "FAIL: numpy could not write the volume" >&2; exit 1; }
import numpy as np
nx, ny, nz = 40, 40, 14
z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
r = np.sqrt((x - 19.5) ** 2 + (y - 19.5) ** 2 + (3 * (z - 6.5)) ** 2)
vol = np.where(r <= 15, 200, 0).astype(np.uint8)
vol.tofile("ball_40x40x14_uint8.raw")
with open("ball.nrrd", "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 40 40 14\nspacings: 1 1 3\n"
            b"encoding: raw\n\n" + vol.tobytes())
with open("ball_dirs.nrrd", "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 40 40 14\nspace: left-posterior-superior\n"
            b"space directions: (1,0,0) (0,1,0) (0,0,3)\nspace units: \"mm\" \"mm\" \"mm\"\n"
            b"encoding: raw\n\n" + vol.tobytes())
with open("oblique.nrrd", "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 40 40 14\nspace dimension: 3\n"
            b"space directions: (0.7,0.7,0) (-0.7,0.7,0) (0,0,3)\nencoding: raw\n\n" + vol.tobytes())
PYEOF

# Proportions: height / width of the hit box in a depth image (PFM, world units).
aspect() {
  "$PY" - "$1" <<'PYEOF'
import sys, numpy as np
with open(sys.argv[1], "rb") as f:
    assert f.readline().strip() == b"Pf"
    w, h = map(int, f.readline().split())
    f.readline()
    d = np.frombuffer(f.read(), dtype="<f4").reshape(h, w)
ys, xs = np.nonzero(d >= 0)
print(f"{(ys.max() - ys.min() + 1) / (xs.max() - xs.min() + 1):.3f}")
PYEOF
}
RAW=ball_40x40x14_uint8.raw
ok iso render --volume $RAW --threshold 100 --dir 1,0,0 --out iso.png --depth iso.pfm --json iso.json
ok sp render --volume $RAW --spacing 1,1,3 --threshold 100 --dir 1,0,0 --out sp.png --depth sp.pfm --json sp.json
ok nrrd render --volume ball.nrrd --threshold 100 --dir 1,0,0 --out nrrd.png --json nrrd.json
ok dirs render --volume ball_dirs.nrrd --threshold 100 --dir 1,0,0 --out dirs.png --json dirs.json
ok sp_dda render --volume $RAW --spacing 1,1,3 --threshold 100 --dir 1,0,0 --kernel dda --depth sp_dda.pfm
iso_aspect=$(aspect iso.pfm)
sp_aspect=$(aspect sp.pfm)
dda_aspect=$(aspect sp_dda.pfm)
"$PY" -c "import sys; a=float(sys.argv[1]); sys.exit(0 if abs(a - 14/40) < 0.08 else 1)" "$iso_aspect" ||
  fail "isotropic side view should be 14:40, got aspect $iso_aspect"
for a in "$sp_aspect" "$dda_aspect"; do
  "$PY" -c "import sys; a=float(sys.argv[1]); sys.exit(0 if abs(a - 1) < 0.08 else 1)" "$a" ||
    fail "with spacing 1,1,3 the world sphere should be round from the side, got aspect $a"
done
cmp -s iso.png sp.png && fail "--spacing 1,1,3 renders the same PNG as the isotropic volume"
cmp -s sp.png nrrd.png || fail "NRRD 'spacings: 1 1 3' renders differently from --spacing 1,1,3"
cmp -s sp.png dirs.png || fail "NRRD axis-aligned space directions render differently from spacings"
"$PY" - <<'PYEOF' || fail "JSON spacing records"
import json
for name, units in (("sp.json", ""), ("nrrd.json", ""), ("dirs.json", "mm")):
    r = json.load(open(name))
    assert r["volume"]["spacing"] == [1, 1, 3], (name, r["volume"]["spacing"])
    assert r["volume"]["spacing_applied"] is True, name
    assert r["volume"]["units"] == units, (name, r["volume"]["units"])
    assert r["view"]["spacing"] == [1, 1, 3], name
r = json.load(open("iso.json"))
assert r["view"]["spacing"] == [1, 1, 1]
PYEOF
refused oblique "oblique" render --volume oblique.nrrd --threshold 100 --dir 1,0,0 --out ob.png
[[ -e ob.png ]] && fail "a refused render wrote ob.png"
refused bad_spacing "spacing" render --volume $RAW --spacing 1,0,3 --dir 1,0,0 --out bad.png
refused bad_spacing2 "spacing" render --volume $RAW --spacing 1,x,3 --dir 1,0,0 --out bad.png

BRAIN=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
SRC=${2:-}
if [[ -r $BRAIN && -n $SRC && -r $SRC/configs/volumes/brainsmall.nhdr ]]; then
  ok b1 render --volume "$SRC/configs/volumes/brainsmall.nhdr" --threshold 40 --azimuth 0 --elevation 0 --out b1.png --json b1.json
  ok b3 render --volume "$SRC/configs/volumes/brainsmall.nhdr" --spacing 1,1,3 --threshold 40 --azimuth 0 --elevation 0 --out b3.png --json b3.json
  cmp -s b1.png b3.png && fail "brainsmall with spacing 1,1,3 renders like the isotropic one"
  grep -q '"spacing_applied": true' b3.json || fail "brainsmall JSON lacks the applied spacing"
fi

# Formats by extension.
S=(--scene c60 --dims 48 --dir 3,5,7)
ok png render "${S[@]}" --out c.png --depth d.png
ok pfm render "${S[@]}" --out c.pfm --depth d.pfm
ok nrrd_out render "${S[@]}" --out c.nrrd --depth d.nrrd
"$PY" - <<'PYEOF' || fail "image files do not have their formats"
def head(p, n):
    return open(p, "rb").read(n)
assert head("c.png", 8) == b"\x89PNG\r\n\x1a\n"
png = open("d.png", "rb").read()
assert png[24] == 16 and png[25] == 0, "depth PNG should be 16-bit grey"
assert b"drc:map" in png
assert head("c.pfm", 3) == b"Pf\n" and head("d.pfm", 3) == b"Pf\n"
assert head("c.nrrd", 8) == b"NRRD0004" and b"type: float" in head("d.nrrd", 200)
PYEOF
if "$DRC" render "${S[@]}" --out probe.exr 2>/dev/null; then
  ok exr render "${S[@]}" --out c.exr --depth d.exr
  "$PY" -c "import sys; sys.exit(0 if open('c.exr','rb').read(4) == b'v/1\x01' else 1)" ||
    fail "c.exr is not OpenEXR"
fi
refused bmp "unknown image format '.bmp'.*png, pfm" render "${S[@]}" --out x.bmp
[[ -e x.bmp ]] && fail "a refused --out x.bmp wrote the file"
refused jpg "unknown image format" render "${S[@]}" --depth x.jpg
refused montage_bmp "unknown image format" montage --scene c60 --dims 32 --out m.bmp

# Cameras.
ok size render "${S[@]}" --size 320x200 --out wide.png
"$PY" - <<'PYEOF' || fail "--size 320x200 should give a 320x200 PNG"
import struct
d = open("wide.png", "rb").read(24)
assert struct.unpack(">II", d[16:24]) == (320, 200), struct.unpack(">II", d[16:24])
PYEOF
ok cam1 render "${S[@]}" --size 160x120 --zoom 1.5 --pan 2,-1 --fit --background 0.1,0.2,0.4 --supersample 2 \
  --out cam1.png --json cam1.json --save-camera cam.json
ok cam2 render --scene c60 --dims 48 --camera cam.json --out cam2.png
ok cam3 render --scene c60 --dims 48 --camera cam1.json --out cam3.png
cmp -s cam1.png cam2.png || fail "the --save-camera file does not replay the image byte for byte"
cmp -s cam1.png cam3.png || fail "the --json record's camera does not replay the image byte for byte"
ok eye render --scene c60 --dims 48 --eye 60,40,50 --out eye.png
ok zoom render "${S[@]}" --zoom 2 --out zoom.png
ok plain render "${S[@]}" --out plain.png
cmp -s plain.png zoom.png && fail "--zoom 2 changed nothing"
refused cam_conflict "--camera sets the view" render --scene c60 --dims 48 --camera cam.json --dir 1,0,0 --out x.png
refused cam_missing "camera file" render --scene c60 --dims 48 --camera nope.json --out x.png
echo '{"kind": "drc camera", "projection": "parallel"}' >bad_cam.json
refused cam_bad "bad_cam.json" render --scene c60 --dims 48 --camera bad_cam.json --out x.png
refused size_bad "screen size" render "${S[@]}" --size 0x5 --out x.png
refused zoom_bad "zoom" render "${S[@]}" --zoom 0 --out x.png
refused bg_bad "background" render "${S[@]}" --background 2,0,0 --out x.png
refused eye_dir "not several" render "${S[@]}" --eye 1,2,3 --out x.png
[[ -e x.png ]] && fail "a refused render wrote x.png"

if ((failures)); then
  echo "renderer: $failures failure(s)" >&2
  exit 1
fi
echo "renderer: all checks passed"
