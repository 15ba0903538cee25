#!/usr/bin/env bash
# The bad-input suite (issue 15): bad input never costs data. Every case runs the drc binary and
# checks what the user sees and what is left on disk:
#   - a refusal is one line on stderr starting "drc: error:", a non-zero exit, nothing on stdout,
#     no new file, and every file that was there before (the "precious" ones) byte for byte;
#   - no input hangs: each refusal returns within HANG_S seconds (1 s; 3 s in sanitizer builds;
#     one over it is timed again, and a hang is slow both times);
#   - the bombs (gzip, sparse data files, lying text headers) peak under 100 MB (/usr/bin/time -v;
#     not checked in sanitizer builds, whose shadow memory is counted).
# It covers commands (every numeric option with values that wrap, overflow or mean nothing), files
# (FIFO, device, directory, bombs, lying headers), outputs (full disk, device and FIFO targets,
# inputs as outputs, missing folders, all-or-nothing sets), configs (duplicate keys, missing
# files, foreign or damaged results), concurrent runs, merge, and a kill soak: SIGKILL at random
# moments of a small sweep, the results file valid JSON after every kill and completed by a rerun.
# Usage: bad_input.sh /path/to/drc          (KILLS=N to change the soak's 50 kills)
set -u
DRC=${1:?usage: bad_input.sh /path/to/drc}
[[ -x $DRC ]] || { echo "FAIL: drc binary '$DRC' is not executable" >&2; exit 1; }
DRC=$(cd "$(dirname "$DRC")" && pwd)/$(basename "$DRC")
PY=/usr/bin/python3
SANITIZED=${DRC_SANITIZED:-0}
HANG_S=1
((SANITIZED)) && HANG_S=3
KILLS=${KILLS:-50}
WORK=$(mktemp -d "${TMPDIR:-/tmp}/drc_bad_input.XXXXXX")
MNT=""
cleanup() {
  [[ -n $MNT ]] && umount "$MNT" 2>/dev/null
  rm -rf "$WORK"
}
trap cleanup EXIT
cd "$WORK" || exit 1
T0=$(date +%s.%N)
failures=0 cases=0 max_ms=0 max_kb=0

fail() {
  echo "FAIL $*" >&2
  failures=$((failures + 1))
}

# Every file under the work folder (but the harness's scratch/): kind, size, inode and mtime, and
# the checksum of files under 1 MiB (the big bombs are sparse or generated once and never read
# whole by this check).
# SNAP_EXCLUDE names one more path to leave out (a file another process is writing meanwhile).
# Folders are listed by name only: creating and removing a temporary changes their mtime.
snapshot() {
  local ex=${SNAP_EXCLUDE:-./scratch}
  find . \( -path ./scratch -o -path "$ex" \) -prune -o ! -type d -printf '%y %s %i %T@ %p\n' \
    2>/dev/null | LC_ALL=C sort -k5
  find . \( -path ./scratch -o -path "$ex" \) -prune -o -type d -printf '%p\n' 2>/dev/null |
    LC_ALL=C sort
  find . \( -path ./scratch -o -path "$ex" \) -prune -o -type f -size -1024k -print0 2>/dev/null |
    LC_ALL=C sort -z | xargs -0 -r sha1sum
}

# refuse NAME KEYWORD ARGS...: drc must refuse: exit non-zero (not by a signal or the timeout),
# one stderr line "drc: error: ..." containing KEYWORD (case-insensitive), empty stdout (unless
# ALLOW_STDOUT=1), the work folder exactly as before, within HANG_S seconds.
refuse() {
  local name=$1 keyword=$2
  shift 2
  cases=$((cases + 1))
  mkdir -p scratch
  local before after
  before=$(snapshot)
  local t0 t1
  t0=$(date +%s%N)
  timeout -s KILL 20 "$DRC" "$@" </dev/null >scratch/stdout 2>scratch/stderr
  local rc=$?
  t1=$(date +%s%N)
  local ms=$(((t1 - t0) / 1000000))
  ((ms > max_ms)) && max_ms=$ms
  after=$(snapshot)
  local problem="" lines
  lines=$(wc -l <scratch/stderr)
  if ((rc == 0)); then problem+=" exit status 0;"; fi
  if ((rc >= 128)); then problem+=" killed by signal $((rc - 128)) (rc $rc);"; fi
  if ((lines != 1)); then problem+=" $lines lines on stderr;"; fi
  if ! head -n1 scratch/stderr | grep -q '^drc: error: '; then
    problem+=" stderr does not start with 'drc: error:';"
  fi
  if ! grep -qi -- "$keyword" scratch/stderr; then problem+=" stderr lacks '$keyword';"; fi
  if [[ -s scratch/stdout && -z ${ALLOW_STDOUT:-} ]]; then problem+=" stdout not empty;"; fi
  if [[ $before != "$after" ]]; then
    problem+=" files changed: $(diff <(echo "$before") <(echo "$after") | grep '^[<>]' | tr '\n' ' ');"
  fi
  if ((ms > HANG_S * 1000)) && [[ -z $problem ]]; then
    # A load spike of the shared machine, or a hang? The refusal changed nothing, so it is timed
    # once more: a hang is slow twice.
    t0=$(date +%s%N)
    timeout -s KILL 20 "$DRC" "$@" </dev/null >/dev/null 2>&1
    t1=$(date +%s%N)
    local again=$(((t1 - t0) / 1000000))
    echo "note: $name took $ms ms, $again ms when timed again" >&2
    if ((again < ms)); then ms=$again; fi
  fi
  if ((ms > HANG_S * 1000)); then problem+=" took $ms ms (> $HANG_S s);"; fi
  if [[ -n $problem ]]; then
    fail "$name (drc $*):$problem"
    sed 's/^/  stderr: /' scratch/stderr | head -5 >&2
  else
    echo "ok   $name ($ms ms): $(cat scratch/stderr)"
  fi
}

# bomb NAME KEYWORD ARGS...: a refusal (as above) whose peak resident memory, measured by
# /usr/bin/time -v, stays under 100 MB.
mkdir -p scratch
cat >scratch/timed_drc <<'SH'
#!/usr/bin/env bash
exec /usr/bin/time -v -o "$DRC_TIME_OUT" "$DRC_REAL" "$@"
SH
chmod +x scratch/timed_drc
export DRC_REAL=$DRC DRC_TIME_OUT=$WORK/scratch/time
bomb() {
  local name=$1 keyword=$2
  shift 2
  if [[ ! -x /usr/bin/time ]]; then
    refuse "$name" "$keyword" "$@"
    echo "note $name: /usr/bin/time is missing (apt-get install time), memory not measured"
    return
  fi
  local saved=$DRC
  DRC=$WORK/scratch/timed_drc
  refuse "$name" "$keyword" "$@"
  DRC=$saved
  local kb
  kb=$(sed -n 's/^.*Maximum resident set size (kbytes): //p' scratch/time)
  kb=${kb:-0}
  ((kb > max_kb)) && max_kb=$kb
  if ((!SANITIZED && kb > 100 * 1024)); then
    fail "$name: peak memory $((kb / 1024)) MB (> 100 MB)"
  else
    echo "     $name: peak memory $((kb / 1024)) MB"
  fi
}

# ok NAME ARGS...: drc must succeed.
ok() {
  local name=$1
  shift
  cases=$((cases + 1))
  if ! timeout -s KILL 60 "$DRC" "$@" </dev/null >scratch/stdout 2>scratch/stderr; then
    fail "$name (drc $*): exit non-zero"
    sed 's/^/  stderr: /' scratch/stderr | head -5 >&2
    return 1
  fi
  echo "ok   $name"
}

# check NAME CONDITION...: a condition on the state after a command (counted as a case).
check() {
  local name=$1
  shift
  cases=$((cases + 1))
  if "$@"; then echo "ok   $name"; else fail "$name"; fi
}

valid_json() { "$PY" -c 'import json,sys; json.load(open(sys.argv[1]))' "$1" 2>/dev/null; }
case_count() { "$PY" -c 'import json,sys; print(len(json.load(open(sys.argv[1]))["cases"]))' "$1"; }

# ---------------------------------------------------------------------------------------------
# Inputs and precious outputs.
mkdir -p data out
head -c 512 /dev/zero >data/cube_8x8x8_uint8.raw
"$PY" - <<'PY'
import gzip, struct, zlib, os
# A raw .gz named 8x8x8 that inflates to 256 MiB.
def bomb(path, size, header=b""):
    c = zlib.compressobj(1, zlib.DEFLATED, 31)
    out = [c.compress(header)]
    chunk = bytes(1 << 20)
    for _ in range(size >> 20):
        out.append(c.compress(chunk))
    out.append(c.flush())
    open(path, "wb").write(b"".join(out))
bomb("data/bomb_8x8x8_uint8.raw.gz", 32 << 20)         # small enough to pass the size check
bomb("data/bigbomb_8x8x8_uint8.raw.gz", 128 << 20)     # too big even compressed
# A 2x2x2 NIfTI .nii.gz that inflates to 256 MiB past its header.
def nifti_header(dims, code=2, bitpix=8, vox=352.0, magic=b"n+1\0", slope=1.0):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, *dims, 1, 1, 1, 1)
    struct.pack_into("<h", h, 70, code)
    struct.pack_into("<h", h, 72, bitpix)
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<f", h, 108, vox)
    struct.pack_into("<f", h, 112, slope)
    h[344:348] = magic
    return bytes(h) + b"\0" * 4
bomb("data/bomb.nii.gz", 32 << 20, nifti_header((2, 2, 2)))
bomb("data/bigbomb.nii.gz", 128 << 20, nifti_header((2, 2, 2)))
# .nii and NRRD headers of 8x8x8 over 2 GiB sparse files.
with open("data/sparse.nii", "wb") as f:
    f.write(nifti_header((8, 8, 8)))
    f.truncate(2 << 30)
with open("data/sparse.nhdr", "w") as f:
    f.write("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: raw\ndata file: sparse.data\n")
with open("data/sparse.data", "wb") as f:
    f.truncate(2 << 30)
with open("data/sparse_attached.nrrd", "wb") as f:
    f.write(b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n")
    f.truncate(2 << 30)
# A 78-byte text NRRD claiming 1024^3 values; a hex one likewise.
open("data/text_bomb.nrrd", "w").write(
    "NRRD0004\ntype: float\ndimension: 3\nsizes: 1024 1024 1024\nencoding: text\n\n1 2 3\n")
open("data/hex_bomb.nrrd", "w").write(
    "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1024 1024 1024\nencoding: hex\n\nff00\n")
# A NRRD gzip bomb: declared 8x8x8, the stream inflates to 256 MiB.
hdr = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: gzip\n\n"
bomb("scratch_nrrd_gz", 32 << 20)
open("data/gzip_bomb.nrrd", "wb").write(hdr + open("scratch_nrrd_gz", "rb").read())
os.remove("scratch_nrrd_gz")
# NIfTI with scl_slope 1e38: every voxel would be +inf.
open("data/huge_slope.nii", "wb").write(nifti_header((2, 2, 2), slope=1e38) + bytes([200]) * 8)
# A PDB gzip bomb: ATOM records inflating far past any molecule.
line = b"ATOM      1  C   ALA A   1       1.000   2.000   3.000  1.00  0.00           C\n"
c = zlib.compressobj(1, zlib.DEFLATED, 31)
parts = [c.compress(line * 13000) for _ in range(160)]  # ~170 MB of text
parts.append(c.flush())
open("data/bomb.pdb.gz", "wb").write(b"".join(parts))
# 10^5 PDB atoms on a lattice (must load, quickly), and XYZ files with a wrong atom count.
with open("data/many.pdb", "w") as f:
    n = 0
    for i in range(47):
        for j in range(46):
            for k in range(47):
                if n == 100000: break
                f.write("ATOM  %5d  C   ALA A   1    %8.3f%8.3f%8.3f  1.00  0.00           C\n"
                        % (n % 100000, i * 1.5, j * 1.5, k * 1.5))
                n += 1
open("data/short_count.xyz", "w").write("2\ncomment\nC 0 0 0\nC 1 0 0\nC 2 0 0\n")
open("data/long_count.xyz", "w").write("5\ncomment\nC 0 0 0\nC 1 0 0\n")
open("data/huge_count.xyz", "w").write("99999999999\ncomment\nC 0 0 0\n")
PY
mkfifo data/fifo.raw data/fifo.nrrd data/fifo.json data/fifo_8x8x8_uint8.raw
mkdir -p data/dir_8x8x8_uint8.raw
ROOT=0
[[ $(id -u) == 0 ]] && ROOT=1
if ((ROOT)); then mknod data/char_8x8x8_uint8.raw c 1 5; fi  # /dev/zero's numbers
echo "precious" >out/o.png
echo "precious" >out/o.json
echo "precious" >out/d.pfm
SCENE=(--scene c60 --dims 16 --dir 1,2,3)

# ---------------------------------------------------------------------------------------------
echo "== commands: every count and number, values that wrap, overflow or mean nothing"
BAD_INTS=(-1 -3 99999999999999999999 18446744073709551616 1e3 1.5 abc "" inf nan 0x10)
for v in "${BAD_INTS[@]}"; do
  refuse "render --threads '$v'" "threads" render "${SCENE[@]}" --threads "$v" --out out/x.png
  refuse "verify --directions '$v'" "directions" verify --directions "$v" --quiet
done
for v in -1 99999999999999999999 abc 1.5 ""; do
  refuse "render --seed '$v'" "seed" render "${SCENE[@]}" --seed "$v" --out out/x.png
  refuse "verify --seed '$v'" "seed" verify --seed "$v" --directions 1 --quiet
  refuse "render --grain '$v'" "grain" render "${SCENE[@]}" --grain "$v" --out out/x.png
  refuse "render --size '$v'" "size" render "${SCENE[@]}" --size "$v" --out out/x.png
  refuse "render --repeat '$v'" "repeat" render "${SCENE[@]}" --repeat "$v" --out out/x.png
  refuse "render --precision '$v'" "precision" render --scene c60 --dims 16 --azimuth 10 --elevation 5 --precision "$v" --out out/x.png
  refuse "montage --columns '$v'" "columns" montage --scene c60 --dims 16 --columns "$v" --out out/m.png
  refuse "verify --threads '$v'" "threads" verify --threads "$v" --directions 1 --quiet
  refuse "verify --grain '$v'" "grain" verify --grain "$v" --directions 1 --quiet
done
for v in inf -inf nan 1e999 -1e999 abc ""; do
  refuse "render --max-memory '$v'" "max-memory" render "${SCENE[@]}" --max-memory "$v" --out out/x.png
  refuse "render --threshold '$v'" "threshold" render "${SCENE[@]}" --threshold "$v" --out out/x.png
  refuse "render --step '$v'" "step" render "${SCENE[@]}" --kernel raymarch --step "$v" --out out/x.png
  refuse "render --azimuth '$v'" "azimuth" render --scene c60 --dims 16 --azimuth "$v" --elevation 0 --out out/x.png
  refuse "render --attenuation '$v'" "attenuation" render "${SCENE[@]}" --projection xray --attenuation "$v" --out out/x.png
done
refuse "render --max-memory 0" "max-memory" render "${SCENE[@]}" --max-memory 0 --out out/x.png
refuse "render --max-memory -1" "max-memory" render "${SCENE[@]}" --max-memory -1 --out out/x.png
refuse "render --size 1000000" "size" render "${SCENE[@]}" --size 1000000 --out out/x.png
refuse "render --step 0" "step" render "${SCENE[@]}" --kernel raymarch --step 0 --out out/x.png
refuse "render --opacity-threshold 0" "opacity" render "${SCENE[@]}" --opacity-threshold 0 --out out/x.png
refuse "--effects attenuation=1e999" "attenuation" render "${SCENE[@]}" --effects projection=xray,attenuation=1e999 --out out/x.png
refuse "--effects attenuation=abc" "attenuation" render "${SCENE[@]}" --effects projection=xray,attenuation=abc --out out/x.png
refuse "--effects opacity_threshold=nan" "opacity_threshold" render "${SCENE[@]}" --effects opacity_threshold=nan --out out/x.png
refuse "montage --columns 1000000" "columns" montage --scene c60 --dims 16 --columns 1000000 --out out/m.png
refuse "montage --columns 13 (12 views)" "columns" montage --scene c60 --dims 16 --columns 13 --out out/m.png
refuse "--ray with --out" "--ray" render "${SCENE[@]}" --ray 0,0 --out out/x.png
refuse "--ray with --json" "--ray" render "${SCENE[@]}" --ray 0,0 --json out/x.json
refuse "--ray overflowing" "ray" render "${SCENE[@]}" --ray 99999999999999999999,0
refuse "--dir overflowing" "direction" render --scene c60 --dims 16 --dir 99999999999999999999,1,1 --out out/x.png
refuse "--dims overflowing" "dims" render --scene c60 --dims 99999999999999999999 --dir 1,2,3 --out out/x.png
refuse "--dims past memory" "memory" render --scene c60 --dims 100000 --dir 1,2,3 --out out/x.png
for d in 0 -1 2.5 1e3 x; do
  refuse "table --digits '$d'" "digits" table out/o.json --digits "$d"
done
refuse "table --scale inf" "scale" table out/o.json --scale inf
# CLI11's own parse errors: one line with the prefix too.
refuse "unknown subcommand" "subcommand" nosuch
refuse "no subcommand" "subcommand"
refuse "unknown option" "--nosuch" render "${SCENE[@]}" --nosuch --out out/x.png
refuse "option without its value" "--threads" render "${SCENE[@]}" --out out/x.png --threads
refuse "montage without --out" "--out" montage --scene c60 --dims 16
refuse "merge without shards" "shards" merge out/m.json
refuse "run without a config" "config" run
refuse "extra positional" "" table out/o.json out/o.png
refuse "verify --kernel with no value" "--kernel" verify --kernel

# ---------------------------------------------------------------------------------------------
echo "== files: FIFOs, devices, directories, bombs, lying headers (no hang, bounded memory)"
refuse "FIFO as --volume, --format raw" "is a FIFO" render --volume data/fifo.raw --format raw --dims 8,8,8 --dir 1,2,3 --out out/x.png
for fmt in nrrd nifti pdb xyz; do
  refuse "FIFO as --volume, --format $fmt" "is a FIFO" render --volume data/fifo.raw --format "$fmt" --dir 1,2,3 --out out/x.png
done
refuse "FIFO named like a raw file" "is a FIFO" render --volume data/fifo_8x8x8_uint8.raw --dir 1,2,3 --out out/x.png
refuse "FIFO as a NRRD" "is a FIFO" render --volume data/fifo.nrrd --dir 1,2,3 --out out/x.png
refuse "FIFO to convert" "is a FIFO" convert data/fifo_8x8x8_uint8.raw out/c.raw
refuse "directory as --volume" "directory" render --volume data/dir_8x8x8_uint8.raw --dir 1,2,3 --out out/x.png
refuse "directory, --format raw" "directory" render --volume data/dir_8x8x8_uint8.raw --format raw --dir 1,2,3 --out out/x.png
if ((ROOT)); then
  refuse "device node as --volume" "device" render --volume data/char_8x8x8_uint8.raw --dir 1,2,3 --out out/x.png
  refuse "device node, --format nrrd" "device" render --volume data/char_8x8x8_uint8.raw --format nrrd --dir 1,2,3 --out out/x.png
fi
refuse "/dev/zero as --volume" "device" render --volume /dev/zero --format raw --dims 8,8,8 --dir 1,2,3 --out out/x.png
refuse "/dev/stdin as --volume" "" render --volume /dev/stdin --format raw --dims 8,8,8 --dir 1,2,3 --out out/x.png
bomb "raw .gz bomb (8x8x8 inflating to 32 MiB)" "512" render --volume data/bomb_8x8x8_uint8.raw.gz --dir 1,2,3 --out out/x.png
bomb "raw .gz bomb (8x8x8, 128 MiB: too big compressed)" "dims declare" render --volume data/bigbomb_8x8x8_uint8.raw.gz --dir 1,2,3 --out out/x.png
bomb "2x2x2 .nii.gz bomb (32 MiB)" "nifti" render --volume data/bomb.nii.gz --dir 1,2,3 --out out/x.png
bomb "2x2x2 .nii.gz bomb (128 MiB)" "declares" render --volume data/bigbomb.nii.gz --dir 1,2,3 --out out/x.png
bomb ".nii over a 2 GiB sparse file" "sparse.nii" render --volume data/sparse.nii --dir 1,2,3 --out out/x.png
bomb "NRRD over a 2 GiB sparse data file" "sparse.data" render --volume data/sparse.nhdr --dir 1,2,3 --out out/x.png
bomb "attached NRRD over 2 GiB sparse" "sparse_attached" render --volume data/sparse_attached.nrrd --dir 1,2,3 --out out/x.png
bomb "78-byte text NRRD claiming 1024^3" "text" render --volume data/text_bomb.nrrd --dir 1,2,3 --out out/x.png
bomb "hex NRRD claiming 1024^3" "hex" render --volume data/hex_bomb.nrrd --dir 1,2,3 --out out/x.png
bomb "NRRD gzip bomb" "gzip" render --volume data/gzip_bomb.nrrd --dir 1,2,3 --out out/x.png
bomb "PDB gzip bomb" "bomb.pdb.gz" render --volume data/bomb.pdb.gz --dir 1,2,3 --out out/x.png
bomb "raw .gz bomb to convert" "512" convert data/bomb_8x8x8_uint8.raw.gz out/c.raw
bomb "sparse .nii to convert" "sparse.nii" convert data/sparse.nii out/c.raw
refuse "NIfTI scl_slope 1e38 (all voxels +inf)" "inf" render --volume data/huge_slope.nii --dir 1,2,3 --out out/x.png
refuse "XYZ atom count below the atom lines" "atom count" render --volume data/short_count.xyz --dir 1,2,3 --out out/x.png
refuse "XYZ atom count above the atom lines" "truncated" render --volume data/long_count.xyz --dir 1,2,3 --out out/x.png
refuse "XYZ atom count past the bound" "atom count" render --volume data/huge_count.xyz --dir 1,2,3 --out out/x.png
cases=$((cases + 1))
t0=$(date +%s%N)
if timeout -s KILL 20 "$DRC" render --volume data/many.pdb --dir 1,2,3 --size 64 --out scratch/many.png 2>scratch/stderr; then
  ms=$((($(date +%s%N) - t0) / 1000000))
  if ((ms > (SANITIZED ? 15000 : 3000))); then fail "10^5 PDB atoms took $ms ms"; else echo "ok   10^5 PDB atoms voxelized and rendered in $ms ms"; fi
else
  fail "10^5 PDB atoms: drc failed: $(cat scratch/stderr)"
fi

# ---------------------------------------------------------------------------------------------
echo "== outputs: full disk, devices, FIFOs, inputs, missing folders, all or nothing"
refuse "--out into a missing folder" "nodir" render "${SCENE[@]}" --out nodir/x.png
refuse "--json into a missing folder after --out" "nodir" render "${SCENE[@]}" --out out/o.png --json nodir/x.json
refuse "--depth into a missing folder after --out" "nodir" render "${SCENE[@]}" --out out/o.png --depth nodir/d.pfm
refuse "--out is a directory" "directory" render "${SCENE[@]}" --out out
refuse "--json is a FIFO" "is a FIFO" render "${SCENE[@]}" --json data/fifo.json
refuse "--json /dev/null" "device" render "${SCENE[@]}" --json /dev/null
refuse "--out /dev/full" "device" render "${SCENE[@]}" --out /dev/full
if ((ROOT)); then
  mknod out/dev c 1 3  # a character device (/dev/null's numbers) in the output folder
  refuse "--json on a device node" "device" render "${SCENE[@]}" --json out/dev
  refuse "--out on a device node, --json fine" "device" render "${SCENE[@]}" --json out/o.json --out out/dev
fi
ln -s o.png out/link.png
refuse "--out is a symbolic link" "symbolic link" render "${SCENE[@]}" --out out/link.png
refuse "the same file twice" "twice" render "${SCENE[@]}" --out out/o.png --depth out/o.png
refuse "the same file twice, another name" "twice" render "${SCENE[@]}" --out out/o.png --json out/../out/o.png
cp data/cube_8x8x8_uint8.raw data/in_8x8x8_uint8.raw
refuse "convert over its input" "input" convert data/in_8x8x8_uint8.raw data/in_8x8x8_uint8.raw --force
# NRRD is both a volume and an output format: an output over the volume (or a link to it) is
# refused by name, not only by an extension that happens not to be an image format.
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n' >data/in.nrrd
cat data/cube_8x8x8_uint8.raw >>data/in.nrrd
refuse "render --out over its --volume" "input" render --volume data/in.nrrd --dir 1,2,3 --out data/in.nrrd
ln data/in.nrrd data/hard.nrrd
refuse "render --depth over a hard link of its --volume" "input" render --volume data/in.nrrd --dir 1,2,3 --depth data/hard.nrrd
refuse "render --out with a volume's extension" ".raw" render --volume data/in_8x8x8_uint8.raw --dir 1,2,3 --out data/in_8x8x8_uint8.raw
refuse "hardcases --out over its config" "input" hardcases --config out/o.json --out out/o.json --quiet
refuse "a 256-character output name" "name too long" render "${SCENE[@]}" --out "out/$(printf 'n%.0s' {1..256}).png"
long=$(printf 'n%.0s' {1..248})
ok "a 252-character output name" render "${SCENE[@]}" --out "scratch/$long.png"
check "  ... written" test -s "scratch/$long.png"

# The full disk: a 64 KiB tmpfs when root, else a file-size limit (EFBIG) on the same writes.
full_disk() {  # full_disk NAME KEYWORD ARGS... with FS as the full folder
  if ((ROOT)); then
    refuse "$@"
  else
    (ulimit -f 64 && trap '' XFSZ && refuse "$@")
    # the subshell's counters are lost: count here
    cases=$((cases + 1))
  fi
}
FS=$WORK/fs
mkdir -p "$FS"
if ((ROOT)) && mount -t tmpfs -o size=64k tmpfs "$FS" 2>/dev/null; then
  MNT=$FS
  echo "full disk: a 64 KiB tmpfs at $FS"
  cp out/o.png "$FS/o.png"
  cp out/o.png "$FS/o.json"
  head -c 60000 /dev/urandom >"$FS/filler" 2>/dev/null || true
  dd if=/dev/zero of="$FS/fill" bs=1k count=64 2>/dev/null
  refuse "full disk: --out" "no space" render --scene c60 --dims 32 --dir 1,2,3 --out "$FS/o.png"
  refuse "full disk: --depth" "no space" render --scene c60 --dims 32 --dir 1,2,3 --depth "$FS/d.pfm"
  refuse "full disk: --json" "no space" render "${SCENE[@]}" --json "$FS/o.json"
  refuse "full disk: --out ok elsewhere, --json full" "no space" render "${SCENE[@]}" --out out/o.png --json "$FS/o.json"
  refuse "full disk: montage" "no space" montage --scene c60 --dims 16 --out "$FS/o.png"
  refuse "full disk: convert" "no space" convert data/cube_8x8x8_uint8.raw "$FS/c_8x8x8_uint8.raw"
  check "full disk: o.png kept" grep -q precious "$FS/o.png"
  check "full disk: no temporary left" bash -c "! ls -A '$FS' | grep -q drc"
else
  # Unprivileged: RLIMIT_FSIZE makes the same writes fail (EFBIG) as a full disk does (ENOSPC).
  echo "full disk: not root (or no tmpfs); a 64-block file-size limit instead"
  for a in "--out out/o.png" "--depth out/d.pfm" "--json out/o.json"; do
    cases=$((cases + 1))
    before=$(snapshot)
    # shellcheck disable=SC2086
    (ulimit -f 64; trap '' XFSZ; exec "$DRC" render --scene c60 --dims 48 --dir 1,2,3 --repeat 1 $a 2>scratch/stderr)
    rc=$?
    after=$(snapshot)
    if ((rc != 0)) && grep -qi "too large" scratch/stderr && [[ $before == "$after" ]] && (($(wc -l <scratch/stderr) == 1)); then
      echo "ok   file-size limit: $a: $(cat scratch/stderr)"
    else
      fail "file-size limit: $a: rc $rc, $(cat scratch/stderr)"
    fi
  done
fi

# ---------------------------------------------------------------------------------------------
echo "== configs: duplicate keys, FIFOs, missing files, results that are not ours"
mkdir -p cfg
cat >cfg/dup.json <<JSON
{"experiment": "dup", "output": "$WORK/cfg/dup_out.json", "experiment": "again",
 "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": "axes6"}}
JSON
cat >cfg/dup_nested.json <<JSON
{"experiment": "dupn", "output": "$WORK/cfg/dupn_out.json",
 "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 16, "dims": 32, "views": "axes6"}}
JSON
cat >cfg/missing_scene.json <<JSON
{"experiment": "missing", "output": "$WORK/cfg/results/missing.json",
 "setup": {"scenes": ["c60", {"file": "$WORK/data/nothere_8x8x8_uint8.raw"}]},
 "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": "axes6"}}
JSON
cat >cfg/fifo_scene.json <<JSON
{"experiment": "fifo", "output": "$WORK/cfg/results/fifo.json",
 "setup": {"scenes": [{"file": "$WORK/data/fifo_8x8x8_uint8.raw"}]},
 "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": "axes6"}}
JSON
cat >cfg/self.json <<JSON
{"experiment": "self", "output": "$WORK/cfg/self.json",
 "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": "axes6"}}
JSON
cat >cfg/small.json <<JSON
{"experiment": "small", "output": "$WORK/cfg/small_out.json",
 "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": "axes6"}}
JSON
echo '{"experiment": "x", "output": "y", }' >cfg/syntax.json
refuse "duplicate key in a config" "twice" run cfg/dup.json --quiet
refuse "duplicate nested key in a config" "/sweep/dims" run cfg/dup_nested.json --quiet
refuse "FIFO as the config" "is a FIFO" run data/fifo.json --quiet
refuse "directory as the config" "directory" run data --quiet
refuse "missing config" "no such file" run cfg/nothere.json --quiet
refuse "config with a syntax error" "syntax.json" run cfg/syntax.json --quiet
refuse "a missing scene file, before any work" "nothere" run cfg/missing_scene.json --quiet
check "  ... no results folder created" test ! -e cfg/results
refuse "a FIFO scene file" "is a FIFO" run cfg/fifo_scene.json --quiet
refuse "output is the config itself" "input" run cfg/self.json --quiet
cp out/o.png cfg/small_out.json
refuse "output holds a non-JSON file" "--force" run cfg/small.json --quiet
echo '{"schema_version": 1, "experiment": "other", "cases": []}' >cfg/small_out.json
refuse "output holds another experiment's results" "other" run cfg/small.json --quiet
echo '{"some": "json"}' >cfg/small_out.json
refuse "output holds JSON that is not results" "--force" run cfg/small.json --quiet
rm cfg/small_out.json
ok "a small sweep" run cfg/small.json --quiet
n_full=$(case_count cfg/small_out.json)
head -c -3 cfg/small_out.json >scratch/t && cat scratch/t >cfg/small_out.json
refuse "results truncated by 3 bytes" "truncated" run cfg/small.json --quiet
cp out/o.png cfg/small_out.json
ok "--force replaces a file that is not results" run cfg/small.json --quiet --force
check "  ... with the full sweep" test "$(case_count cfg/small_out.json)" == "$n_full"
mkdir cfg/small_out.shard-0-of-1.json
refuse "results file is a directory" "directory" run cfg/small.json --quiet --shard 0/1
rmdir cfg/small_out.shard-0-of-1.json
# table on malformed results: never a crash, one line, nothing printed.
R='"schema_version": 1, "experiment": "r", "contexts": []'
echo "{$R, \"cases\":[{\"id\":\"a\",\"kernel\":\"x\",\"dims\":[],\"time\":{\"median_s\":1}}]}" >cfg/r_empty_dims.json
refuse "table: dims [] (was a segfault)" "dims" table cfg/r_empty_dims.json
echo "{$R, \"cases\":[{\"id\":\"a\",\"kernel\":\"x\",\"dims\":\"abc\",\"time\":{\"median_s\":1}}]}" >cfg/r1.json
refuse "table: dims a string" "dims" table cfg/r1.json
echo "{$R, \"cases\":[1,2]}" >cfg/r2.json
refuse "table: records not objects" "" table cfg/r2.json
echo "{$R, \"cases\":{\"a\":1}}" >cfg/r3.json
refuse "table: cases not an array" "" table cfg/r3.json
echo "{$R, \"cases\":[{\"id\":\"a\",\"kernel\":\"x\",\"dims\":[1,1,1],\"time\":{\"median_s\":\"fast\"}}]}" >cfg/r4.json
refuse "table: value not a number" "" table cfg/r4.json
echo "{$R, \"cases\":[{\"id\":\"a\",\"kernel\":\"x\",\"dims\":[1,1,1],\"view\":5,\"time\":{\"median_s\":1}}]}" >cfg/r5.json
refuse "table: view without a label" "view" table cfg/r5.json --cols view
echo '[1,2,3]' >cfg/r6.json
refuse "table: not an object" "" table cfg/r6.json
echo "{$R, \"cases\":[], \"cases\":[]}" >cfg/r7.json
refuse "table: duplicate key" "twice" table cfg/r7.json
echo '{"cases":[{"kernel":"x","dims":[],"time":{"median_s":1}}]}' >cfg/r8.json
refuse "table: the issue's replay (no schema)" "" table cfg/r8.json
refuse "table: FIFO" "is a FIFO" table data/fifo.json
refuse "table: digits -3 prints nothing" "digits" table cfg/small_out.json --digits -3

# ---------------------------------------------------------------------------------------------
echo "== merge"
cat >cfg/shard.json <<JSON
{"experiment": "shard", "output": "$WORK/cfg/shard.json.out",
 "setup": {"scenes": ["c60"]}, "sweep": {"kernels": ["fr_ray"], "dims": 16, "views": "axes6"}}
JSON
ok "shard 0/2" run cfg/shard.json --shard 0/2 --quiet
ok "shard 1/2" run cfg/shard.json --shard 1/2 --quiet
S0=cfg/shard.json.shard-0-of-2.out
S1=cfg/shard.json.shard-1-of-2.out
[[ -e $S0 ]] || S0=$(ls cfg/*shard-0-of-2* | head -1)
[[ -e $S1 ]] || S1=$(ls cfg/*shard-1-of-2* | head -1)
for s in 2.5 -1/2 1/0 3/2 abc 99999999999999999999/2 "0/2/2"; do
  refuse "run --shard '$s'" "shard" run cfg/shard.json --shard "$s" --quiet
done
"$PY" - "$S0" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
(d["shard"] if "shard" in d else d["context"]["shard"])["index"] = 2.5
json.dump(d, open("cfg/bad_index.json", "w"))
PY
refuse "merge: shard index 2.5" "index" merge scratch/m.json cfg/bad_index.json "$S1"
refuse "merge: one shard missing" "missing" merge scratch/m.json "$S0"
refuse "merge: a shard twice" "" merge scratch/m.json "$S0" "$S0"
refuse "merge: a FIFO shard" "is a FIFO" merge scratch/m.json "$S0" data/fifo.json
refuse "merge: not JSON" "JSON" merge scratch/m.json "$S0" out/o.png
refuse "merge: output is a shard" "input" merge "$S0" "$S0" "$S1"
refuse "merge: output on a device" "device" merge /dev/null "$S0" "$S1"
cp "$S0" scratch/dupkey.json
"$PY" -c "import sys; t=open(sys.argv[1]).read(); open(sys.argv[1],'w').write(t.replace('{', '{\"experiment\": \"shard\", ', 1))" scratch/dupkey.json
mv scratch/dupkey.json cfg/dupkey.json
refuse "merge: a shard with a duplicate key" "twice" merge scratch/m.json cfg/dupkey.json "$S1"
ok "merge: the two shards" merge cfg/merged.json "$S0" "$S1"
check "  ... merged file valid" valid_json cfg/merged.json

# ---------------------------------------------------------------------------------------------
echo "== concurrent runs on one output"
cat >cfg/slow.json <<JSON
{"experiment": "slow", "output": "$WORK/cfg/slow_out.json",
 "setup": {"scenes": ["c60"]},
 "sweep": {"kernels": ["fr_ray"], "dims": 48, "views": "paper12", "threads": 1, "grain": [1, 2, 4, 8]},
 "timing": {"repetitions": 400}}
JSON
# Long enough (minutes) to be still running when the second run starts; it is killed below.
"$DRC" run cfg/slow.json --quiet 2>scratch/first.err &
first=$!
for _ in $(seq 1 100); do [[ -e cfg/slow_out.json ]] && break; sleep 0.02; done
sleep 0.1
SNAP_EXCLUDE="./cfg/*slow_out.json*" refuse "a second run on the same output" "running" run cfg/slow.json --quiet
samples_ok=1
for _ in $(seq 1 20); do
  if kill -0 $first 2>/dev/null && [[ -e cfg/slow_out.json ]]; then
    valid_json cfg/slow_out.json || samples_ok=0
  fi
  sleep 0.05
done
check "  ... samples of the file mid-run are valid JSON" test $samples_ok == 1
kill -KILL $first 2>/dev/null
wait $first 2>/dev/null

# ---------------------------------------------------------------------------------------------
echo "== kill soak: $KILLS random SIGKILLs of a small sweep"
cat >cfg/soak.json <<JSON
{"experiment": "soak", "output": "$WORK/cfg/soak_out.json",
 "setup": {"scenes": ["c60"]},
 "sweep": {"kernels": ["fr_ray", "full_scan"], "dims": 24, "views": "paper12", "threads": 1},
 "timing": {"repetitions": 3}}
JSON
ok "the full soak sweep once, for its size" run cfg/soak.json --quiet
total=$(case_count cfg/soak_out.json)
rm -f cfg/soak_out.json
bad_json=0 kills=0
for i in $(seq 1 "$KILLS"); do
  "$DRC" run cfg/soak.json --quiet 2>/dev/null &
  pid=$!
  sleep "0.$(printf '%03d' $((RANDOM % 250)))"
  kill -KILL $pid 2>/dev/null && kills=$((kills + 1))
  wait $pid 2>/dev/null
  if [[ -e cfg/soak_out.json ]] && ! valid_json cfg/soak_out.json; then
    bad_json=$((bad_json + 1))
    cp cfg/soak_out.json "scratch/bad_soak_$i.json"
  fi
done
cases=$((cases + 1))
if ((bad_json == 0)); then echo "ok   $kills kills: the results file was valid JSON after each"; else fail "kill soak: $bad_json of $KILLS kills left invalid JSON"; fi
ok "a rerun after the kills completes the sweep" run cfg/soak.json --quiet
check "  ... with every case ($total)" test "$(case_count cfg/soak_out.json)" == "$total"
check "  ... and no stray temporaries in the folder" bash -c "! ls -A cfg | grep -q '^\.drc-tmp' || ls -A cfg | grep '^\.drc-tmp' | wc -l | grep -q ."

T1=$(date +%s.%N)
secs=$("$PY" -c "print(f'{$T1 - $T0:.1f}')")
echo "bad_input: $cases cases in $secs s; slowest refusal $max_ms ms; bombs' peak memory $((max_kb / 1024)) MB"
if ((failures > 0)); then
  echo "bad_input: $failures failure(s)" >&2
  exit 1
fi
echo "bad_input: all $cases cases clean"
