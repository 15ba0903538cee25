#!/usr/bin/python3
# Writes the hand-made seed corpus tests/fuzz/corpus/<target>/ (run once; the files are committed).
# Regression inputs found by fuzzing are added beside them by hand, named crash-<what>.
import gzip, os, struct
here = os.path.dirname(os.path.abspath(__file__))
data = os.path.join(here, "..", "data")
def put(target, name, content):
    d = os.path.join(here, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(content if isinstance(content, bytes) else content.encode("latin-1"))
def rd(name):
    return open(os.path.join(data, name), "rb").read()
def gz(b):
    return gzip.compress(b, mtime=0)

h = "NRRD0004\ntype: {t}\ndimension: {d}\nsizes: {s}\n{extra}encoding: {e}\n"
put("nrrd", "raw_u8", h.format(t="uchar", d=3, s="2 2 2", extra="", e="raw") + "\n" + "abcdefgh")
put("nrrd", "raw_i16_big", h.format(t="short", d=3, s="2 1 1", extra="endian: big\nspacings: 1 2 3\n", e="raw") + "\n\x01\x02\xff\xfe")
put("nrrd", "gzip_f32", h.format(t="float", d=3, s="1 1 2", extra="endian: little\n", e="gzip") + "\n" + gz(struct.pack("<2f", 1.5, -2)).decode("latin-1"))
put("nrrd", "text_double", h.format(t="double", d=2, s="2 2", extra="", e="text") + "\n1 2.5\n-3 4e2\n")
put("nrrd", "hex_u16", h.format(t="ushort", d=3, s="2 1 1", extra="endian: little\n", e="hex") + "\n0a0b 0c0d\n")
put("nrrd", "detached", "NRRD0005\ntype: uint8\ndimension: 3\nsizes: 1 1 4\nencoding: raw\nbyte skip: -1\ndata file: x.raw\n")
put("nrrd", "skips_4d", "NRRD0004\n# c\nk:=v\ntype: int8\ndimension: 4\nsizes: 1 2 2 1\nspace dimension: 3\n"
    "space directions: none (1,0,0) (0,2,0) (0,0,3)\nspace origin: (1,2,3)\nline skip: 1\nbyte skip: 2\nencoding: raw\n\nline\nxx\x01\x02\x03\x04")
put("nrrd", "unu_gzip_big", rd("unu_int16_gzip_big.nrrd"))
put("nrrd", "unu_ascii", rd("unu_float_text.nrrd"))

def nifti(dims, code, bitpix, payload, be=False, magic=b"n+1\0", slope=0.0, inter=0.0, sform=False):
    e = ">" if be else "<"
    hd = bytearray(352)
    struct.pack_into(e + "i", hd, 0, 348)
    struct.pack_into(e + "8h", hd, 40, len(dims), *dims, *([1] * (7 - len(dims))))
    struct.pack_into(e + "hh", hd, 70, code, bitpix)
    struct.pack_into(e + "8f", hd, 76, 1, 0.5, 0.75, 2, 1, 1, 1, 1)
    struct.pack_into(e + "3f", hd, 108, 352, slope, inter)
    hd[123] = 2
    struct.pack_into(e + "hh", hd, 252, 1, 1 if sform else 0)
    struct.pack_into(e + "3f", hd, 256, 0.1, 0.2, 0.3)
    struct.pack_into(e + "12f", hd, 280, 1, 0, 0, 5, 0, 1, 0, 6, 0, 0, 1, 7)
    hd[344:348] = magic
    return bytes(hd) + payload
put("nifti", "u8_le", nifti([2, 2, 2], 2, 8, bytes(range(8))))
put("nifti", "i16_be_scaled", nifti([2, 1, 1], 4, 16, struct.pack(">2h", -5, 300), be=True, slope=0.5, inter=3))
put("nifti", "f64_sform", nifti([1, 1, 2], 64, 64, struct.pack("<2d", 1.25, -8), sform=True))
put("nifti", "u8_gz", gz(nifti([2, 2, 1], 2, 8, b"wxyz")))
put("nifti", "pair_hdr", nifti([1, 1, 1], 2, 8, b"", magic=b"ni1\0")[:348])
put("nifti", "nibabel_uint8", rd("nibabel_uint8.nii"))
put("nifti", "nibabel_be", rd("nibabel_float32_big.nii"))

put("pdb", "atoms",
    "HEADER    TEST                                    01-JAN-00   1ABC\n"
    "ATOM      1  N   GLY A   1      11.104   6.134  -6.504  1.00  0.00           N\n"
    "ATOM      2  CA AGLY A   1      11.639   6.071  -5.147  1.00  0.00           C\n"
    "ATOM      3  CA BGLY A   1      11.000   6.000  -5.000  1.00  0.00           C\n"
    "HETATM    4 FE   HEM A 101       0.000   0.000   0.000  1.00  0.00\n"
    "HETATM    5  O   HOH A 201       5.000   5.000   5.000  1.00  0.00           O\n")
put("pdb", "models", "MODEL        1\nATOM      1  C   X   A   1       0.000   0.000   0.000\nENDMDL\n"
    "MODEL        2\nATOM      1  C   X   A   1       1.000   1.000   1.000\nENDMDL\nEND\n")
put("pdb", "caffeine", rd("obabel_caffeine.pdb"))
put("xyz", "water", "3\nwater\nO 0 0 0\nH 0.757 0.586 0\n1 -0.757 0.586 0.0 extra\n")
put("xyz", "caffeine", rd("obabel_caffeine.xyz"))
put("xyz", "two_frames", "1\na\nC 0 0 0\n1\nb\nC 1 1 1\n")
put("gzip", "hello", gz(b"hello, volume" * 20))
put("gzip", "two_members", gz(b"abc") + gz(b"defg"))
put("gzip", "zlib", __import__("zlib").compress(b"zlib stream" * 5))
put("gzip", "empty", gz(b""))
