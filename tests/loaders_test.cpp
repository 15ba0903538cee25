// Loaders: files written by tools drc did not write (teem's unu, nibabel, nifti_tool, Open Babel;
// tests/data/make_samples.sh), files written here byte by byte from the specs, and every kind of
// bad input, through the parsers and through load_volume and the drc binary.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "harness/io/load_common.hpp"
#include "harness/io/load_molecule.hpp"
#include "harness/io/load_nifti.hpp"
#include "harness/io/load_nrrd.hpp"
#include "harness/io/load_pdb.hpp"
#include "harness/io/load_raw.hpp"
#include "harness/io/load_xyz.hpp"
#include "harness/io/volume_source.hpp"
#include "tests/support/bytes.hpp"

namespace drc {
namespace {

using test::as_bytes;
using test::gzip;

namespace fs = std::filesystem;

std::string data_path(const std::string& name) {
  return std::string(DRC_SOURCE_DIR) + "/tests/data/" + name;
}

// The formulas of tests/data/make_samples.sh.
double sample_a(std::int64_t x, std::int64_t y, std::int64_t z) {
  return static_cast<double>(x + 10 * y + 100 * z - 50);
}
double sample_b(std::int64_t x, std::int64_t y, std::int64_t z) {
  return static_cast<double>(3 * x + 7 * y + 11 * z);
}
double sample_c(std::int64_t x, std::int64_t y, std::int64_t z) {
  return 0.25 * static_cast<double>(x) - 1.5 * static_cast<double>(y) + 2 * static_cast<double>(z) +
         0.125;
}

template <class F>
void expect_values(const Volume& v, F&& f, double tol = 0) {
  const Dims& d = v.dims();
  for (std::int64_t z = 0; z < d[2]; ++z)
    for (std::int64_t y = 0; y < d[1]; ++y)
      for (std::int64_t x = 0; x < d[0]; ++x)
        ASSERT_NEAR(v.value(v.index(x, y, z)), f(x, y, z), tol)
            << "voxel " << x << "," << y << "," << z;
}

class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/drc_loaders_XXXXXX";
    path_ = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream(file(name), std::ios::binary) << bytes;
    return file(name);
  }
  std::size_t count() const {
    return static_cast<std::size_t>(
        std::distance(fs::directory_iterator(path_), fs::directory_iterator()));
  }

 private:
  std::string path_;
};

LoadedVolume nrrd(const std::string& text, std::uint64_t max_bytes = Volume::kDefaultMaxBytes) {
  LoadOptions opt;
  opt.path = "test.nrrd";
  opt.max_bytes = max_bytes;
  return parse_nrrd(as_bytes(text), opt);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// ---- NRRD: files from teem's unu ------------------------------------------------------------

TEST(Nrrd, UnuGzipBigEndianInt16WithSpacings) {
  VolumeSource s;
  s.file = data_path("unu_int16_gzip_big.nrrd");
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.format, "nrrd");
  EXPECT_EQ(l.volume.dims(), (Dims{5, 4, 3}));
  EXPECT_EQ(l.volume.dtype(), DType::f32);  // int16 with negatives: float32, exact
  EXPECT_EQ(l.spacing, (Vec3{0.5, 1, 2}));
  ASSERT_EQ(l.notes.size(), 1u);
  EXPECT_NE(l.notes[0].find("int16 voxels stored as float32"), std::string::npos) << l.notes[0];
  EXPECT_NE(l.notes[0].find("exact"), std::string::npos);
  expect_values(l.volume, sample_a);
}

TEST(Nrrd, UnuDetachedHeaderWithSpaceDirections) {
  VolumeSource s;
  s.file = data_path("nrrd_uint8_detached.nhdr");
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.volume.dims(), (Dims{6, 5, 4}));
  EXPECT_EQ(l.volume.dtype(), DType::u8);
  EXPECT_EQ(l.spacing, (Vec3{0.5, 0.75, 1.25}));
  EXPECT_EQ(l.axes[1], (Vec3{0, 0.75, 0}));
  EXPECT_EQ(l.origin, (Vec3{10, 20, 30}));
  EXPECT_TRUE(l.notes.empty());
  expect_values(l.volume, sample_b);
}

TEST(Nrrd, UnuAsciiFloatAndRawDouble) {
  VolumeSource s;
  s.file = data_path("unu_float_text.nrrd");
  const LoadedVolume t = load_volume(s);
  EXPECT_EQ(t.volume.dims(), (Dims{3, 3, 2}));
  EXPECT_EQ(t.volume.dtype(), DType::f32);
  expect_values(t.volume, sample_c);
  s.file = data_path("unu_double_raw.nrrd");
  const LoadedVolume d = load_volume(s);
  EXPECT_EQ(d.volume.dims(), (Dims{4, 3, 2}));
  EXPECT_EQ(d.volume.dtype(), DType::f32);
  expect_values(d.volume, sample_c);  // multiples of 1/8: exact in float32
}

// ---- NRRD: written here from the spec -------------------------------------------------------

TEST(Nrrd, HandWrittenUint16LittleRawWithCommentsAndKeyValues) {
  std::string data;
  for (int i = 0; i < 8; ++i) {
    const int v = 1000 * i + 7;
    data += static_cast<char>(v & 0xff);
    data += static_cast<char>(v >> 8);
  }
  const LoadedVolume l = nrrd(
      "NRRD0004\r\n# a comment\r\ncreator:=hand\r\ntype: unsigned short\r\n"
      "dimension: 3\r\nsizes: 2 2 2\r\nendian: little\r\nencoding: raw\r\n"
      "kinds: domain domain domain\r\n\r\n" +
      data);
  EXPECT_EQ(l.volume.dtype(), DType::u16);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(l.volume.value(static_cast<std::size_t>(i)), 1000 * i + 7);
}

TEST(Nrrd, LineSkipByteSkipAndHex) {
  const LoadedVolume skip = nrrd(
      "NRRD0005\ntype: uint8\ndimension: 3\nsizes: 2 1 2\nencoding: raw\n"
      "line skip: 1\nbyte skip: 3\n\nignored line\nXYZ\x01\x02\x03\x04");
  EXPECT_EQ(skip.volume.dims(), (Dims{2, 1, 2}));
  EXPECT_EQ(skip.volume.value(0), 1);
  EXPECT_EQ(skip.volume.value(3), 4);
  const LoadedVolume tail = nrrd(
      "NRRD0005\ntype: uint8\ndimension: 3\nsizes: 2 1 1\nencoding: raw\n"
      "byte skip: -1\n\nanything before\x05\x06");
  EXPECT_EQ(tail.volume.value(1), 6);
  const LoadedVolume hex = nrrd(
      "NRRD0004\ntype: int16\ndimension: 3\nsizes: 2 1 1\nendian: big\n"
      "encoding: hex\n\n01 02\nFF fe\n");
  EXPECT_EQ(hex.volume.dtype(), DType::f32);  // int16 with a negative value
  EXPECT_EQ(hex.volume.value(0), 258);
  EXPECT_EQ(hex.volume.value(1), -2);
}

TEST(Nrrd, IntegerTypesGoToTheNearestFittingType) {
  const LoadedVolume i8 =
      nrrd(std::string("NRRD0004\ntype: signed char\ndimension: 3\nsizes: 3 1 1\n"
                       "encoding: raw\n\n") +
           "\x01\x02\x7f");
  EXPECT_EQ(i8.volume.dtype(), DType::u8);  // all >= 0
  EXPECT_EQ(i8.volume.value(2), 127);
  const LoadedVolume u32 = nrrd(std::string("NRRD0004\ntype: uint32\ndimension: 3\nsizes: 2 1 1\n"
                                            "endian: little\nencoding: raw\n\n") +
                                std::string("\x10\x27\0\0\xff\xff\0\0", 8));
  EXPECT_EQ(u32.volume.dtype(), DType::u16);
  EXPECT_EQ(u32.volume.value(0), 10000);
  EXPECT_EQ(u32.volume.value(1), 65535);
  const LoadedVolume big = nrrd(std::string("NRRD0004\ntype: int32\ndimension: 3\nsizes: 1 1 1\n"
                                            "endian: big\nencoding: raw\n\n") +
                                std::string("\x01\0\0\x01", 4));
  EXPECT_EQ(big.volume.dtype(), DType::f32);
  EXPECT_EQ(big.volume.value(0), 16777217.0f);  // past 2^24: rounded, and said so
  EXPECT_NE(big.notes.at(0).find("rounded"), std::string::npos);
}

TEST(Nrrd, TwoAndFourDimensionalShapes) {
  const LoadedVolume img = nrrd(std::string("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 3 2\n"
                                            "spacings: 0.5 0.25\nencoding: raw\n\n") +
                                "abcdef");
  EXPECT_EQ(img.volume.dims(), (Dims{3, 2, 1}));
  EXPECT_EQ(img.spacing, (Vec3{0.5, 0.25, 1}));
  const LoadedVolume four = nrrd(std::string("NRRD0004\ntype: uchar\ndimension: 4\nsizes: 1 2 2 2\n"
                                             "space directions: none (2,0,0) (0,2,0) (0,0,2)\n"
                                             "encoding: gzip\n\n") +
                                 gzip("12345678"));
  EXPECT_EQ(four.volume.dims(), (Dims{2, 2, 2}));
  EXPECT_EQ(four.spacing, (Vec3{2, 2, 2}));
  EXPECT_EQ(four.volume.value(7), '8');
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 4\nsizes: 2 2 2 2\nencoding: raw\n\n" +
                   std::string(16, 'x'));
            }).find("only 3-D scalar"),
            std::string::npos);
}

// ---- NIfTI-1 --------------------------------------------------------------------------------

TEST(Nifti, NibabelScaledInt16Gzip) {
  VolumeSource s;
  s.file = data_path("nibabel_int16_scaled.nii.gz");
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.format, "nifti");
  EXPECT_EQ(l.volume.dims(), (Dims{5, 4, 3}));
  EXPECT_EQ(l.volume.dtype(), DType::f32);
  EXPECT_NEAR(l.spacing[0], 0.8, 1e-6);
  EXPECT_NEAR(l.spacing[1], 0.9, 1e-6);
  EXPECT_NEAR(l.spacing[2], 1.5, 1e-6);
  EXPECT_EQ(l.spacing_unit, "mm");
  expect_values(l.volume, [](auto x, auto y, auto z) { return 2 * sample_a(x, y, z) - 10; });
}

TEST(Nifti, NibabelUint8AndBigEndianFloat32) {
  VolumeSource s;
  s.file = data_path("nibabel_uint8.nii");
  const LoadedVolume u8 = load_volume(s);
  EXPECT_EQ(u8.volume.dtype(), DType::u8);
  EXPECT_EQ(u8.volume.dims(), (Dims{6, 5, 4}));
  EXPECT_EQ(u8.spacing, (Vec3{1, 2, 3}));
  EXPECT_EQ(u8.axes[2], (Vec3{0, 0, 3}));  // nibabel writes the affine as the sform
  expect_values(u8.volume, sample_b);
  s.file = data_path("nibabel_float32_big.nii");
  const LoadedVolume be = load_volume(s);
  EXPECT_EQ(be.volume.dtype(), DType::f32);
  EXPECT_EQ(be.volume.dims(), (Dims{3, 3, 2}));
  EXPECT_EQ(be.spacing, (Vec3{0.5, 0.5, 0.5}));
  expect_values(be.volume, sample_c);
}

// A NIfTI-1 header written field by field from nifti1.h.
struct NiftiSpec {
  std::array<std::int16_t, 8> dim{3, 2, 2, 2, 1, 1, 1, 1};
  std::int16_t datatype = 2, bitpix = 8;
  float vox_offset = 352, slope = 0, inter = 0;
  std::array<float, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};
  const char* magic = "n+1";
  bool big_endian = false;
  std::int32_t sizeof_hdr = 348;
};

std::string nifti_bytes(const NiftiSpec& s, const std::string& data) {
  std::string h(352, '\0');
  auto put = [&](std::size_t off, const void* p, std::size_t n) {
    std::memcpy(h.data() + off, p, n);
    if (s.big_endian)
      std::reverse(h.begin() + static_cast<std::ptrdiff_t>(off),
                   h.begin() + static_cast<std::ptrdiff_t>(off + n));
  };
  put(0, &s.sizeof_hdr, 4);
  for (std::size_t i = 0; i < 8; ++i) put(40 + 2 * i, &s.dim[i], 2);
  put(70, &s.datatype, 2);
  put(72, &s.bitpix, 2);
  for (std::size_t i = 0; i < 8; ++i) put(76 + 4 * i, &s.pixdim[i], 4);
  put(108, &s.vox_offset, 4);
  put(112, &s.slope, 4);
  put(116, &s.inter, 4);
  std::memcpy(h.data() + 344, s.magic, std::strlen(s.magic) + 1);
  return h + data;
}

LoadedVolume nifti(const std::string& bytes, std::uint64_t max_bytes = Volume::kDefaultMaxBytes) {
  LoadOptions opt;
  opt.path = "test.nii";
  opt.max_bytes = max_bytes;
  return parse_nifti(as_bytes(bytes), opt);
}

TEST(Nifti, HandWrittenBothByteOrdersAndScaling) {
  NiftiSpec s;
  s.datatype = 512;  // uint16
  s.bitpix = 16;
  s.dim = {3, 2, 1, 1, 1, 1, 1, 1};
  s.big_endian = true;
  const LoadedVolume be = nifti(nifti_bytes(s, std::string("\x01\x02\xff\xff", 4)));
  EXPECT_EQ(be.volume.dtype(), DType::u16);
  EXPECT_EQ(be.volume.value(0), 258);
  EXPECT_EQ(be.volume.value(1), 65535);
  s.big_endian = false;
  s.slope = 0.5f;
  s.inter = 1.0f;
  const LoadedVolume scaled = nifti(nifti_bytes(s, std::string("\x04\x00\x03\x00", 4)));
  EXPECT_EQ(scaled.volume.dtype(), DType::f32);  // 0.5 * 3 + 1 = 2.5 is no integer
  EXPECT_EQ(scaled.volume.value(0), 3);
  EXPECT_EQ(scaled.volume.value(1), 2.5);
  s.slope = 2.0f;
  const LoadedVolume integral = nifti(nifti_bytes(s, std::string("\x04\x00\x03\x00", 4)));
  EXPECT_EQ(integral.volume.dtype(), DType::u16);  // 9 and 7: integers, so uint16 holds them
  EXPECT_EQ(integral.volume.value(0), 9);
  EXPECT_EQ(integral.volume.value(1), 7);
}

// ---- PDB and XYZ ----------------------------------------------------------------------------

TEST(Molecule, OpenBabelCaffeinePdbAndXyzAgree) {
  const Bytes pdb = read_file_bytes(data_path("obabel_caffeine.pdb"), 1 << 20);
  const Bytes xyz = read_file_bytes(data_path("obabel_caffeine.xyz"), 1 << 20);
  const Molecule a = parse_pdb(pdb, "pdb");
  const Molecule b = parse_xyz(xyz, "xyz");
  ASSERT_EQ(a.atoms.size(), 24u);  // C8H10N4O2
  ASSERT_EQ(b.atoms.size(), 24u);
  std::map<std::string, int> count;
  for (std::size_t i = 0; i < a.atoms.size(); ++i) {
    ++count[a.atoms[i].element];
    EXPECT_EQ(a.atoms[i].element, b.atoms[i].element);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.atoms[i].position[k], b.atoms[i].position[k], 1e-9);
  }
  EXPECT_EQ(count, (std::map<std::string, int>{{"C", 8}, {"H", 10}, {"N", 4}, {"O", 2}}));
  EXPECT_EQ(a.atoms[0].position, (Vec3{-3.246, -1.136, 0.032}));
}

TEST(Molecule, PdbElementsColumnsAndFallbacks) {
  const std::string pdb =
      "HEADER    TEST                                    01-JAN-00   1ABC\n"
      "ATOM      1  CA  ALA A   1      11.104   6.134  -6.504  1.00  0.00           C\n"
      "ATOM      2  CA AALA A   2       1.000   2.000   3.000  1.00  0.00\n"
      "ATOM      3  CA BALA A   2       9.000   9.000   9.000  1.00  0.00\n"
      "HETATM    4 CA    CA A 101       0.000   0.000   0.000  1.00  0.00\n"
      "HETATM    5 FE   HEM A 102      -1.500   0.000   0.000\n"
      "HETATM    6  O   HOH A 201       5.000   5.000   5.000  1.00  0.00           O\n"
      "HETATM    7 1HB  ALA A   3       0.500   0.500   0.500  1.00  0.00\n";
  const Molecule m = parse_pdb(as_bytes(pdb), "pdb");
  EXPECT_EQ(m.name, "1ABC");
  ASSERT_EQ(m.atoms.size(), 5u);  // altloc B and the water dropped
  EXPECT_EQ(m.atoms[0].element, "C");
  EXPECT_EQ(m.atoms[1].element, "C");  // " CA " without columns 77-78: carbon alpha
  EXPECT_EQ(m.atoms[1].position, (Vec3{1, 2, 3}));
  EXPECT_EQ(m.atoms[2].element, "Ca");  // "CA  " starting in column 13: calcium
  EXPECT_EQ(m.atoms[3].element, "Fe");
  EXPECT_EQ(m.atoms[4].element, "H");
  EXPECT_EQ(parse_pdb(as_bytes(pdb), "pdb", true).atoms.size(), 6u);
}

TEST(Molecule, PdbFirstModelOnly) {
  const std::string pdb =
      "MODEL        1\n"
      "ATOM      1  N   GLY A   1       1.000   1.000   1.000  1.00  0.00           N\n"
      "ENDMDL\nMODEL        2\n"
      "ATOM      1  N   GLY A   1       2.000   2.000   2.000  1.00  0.00           N\n"
      "ENDMDL\nEND\n";
  const Molecule m = parse_pdb(as_bytes(pdb), "pdb");
  ASSERT_EQ(m.atoms.size(), 1u);
  EXPECT_EQ(m.atoms[0].position, (Vec3{1, 1, 1}));
}

TEST(Molecule, XyzAtomicNumbersAndExtraColumns) {
  const Molecule m =
      parse_xyz(as_bytes("3\nwater\n8 0 0 0\nH 0.757 0.586 0.0 extra\n1 -0.757 0.586 0\n"), "xyz");
  EXPECT_EQ(m.name, "water");
  ASSERT_EQ(m.atoms.size(), 3u);
  EXPECT_EQ(m.atoms[0].element, "O");
  EXPECT_EQ(m.atoms[2].element, "H");
  EXPECT_EQ(m.atoms[1].position, (Vec3{0.757, 0.586, 0}));
}

TEST(Molecule, VoxelizesVanDerWaalsSpheresWithMargin) {
  Molecule m;
  m.atoms.push_back({"C", {5, -3, 2}});
  MoleculeGrid g;
  g.voxel = 0.25;
  const LoadedVolume l = voxelize_molecule(m, g, Volume::kDefaultMaxBytes, "m");
  // Extent 2 * 1.70 (Bondi C) + 2 * 2 (margin) = 7.4 Å = 29.6 voxels: 31 samples per axis.
  EXPECT_EQ(l.volume.dims(), (Dims{31, 31, 31}));
  EXPECT_EQ(l.spacing, (Vec3{0.25, 0.25, 0.25}));
  ASSERT_TRUE(l.scene.has_value());
  ASSERT_EQ(l.scene->spheres.size(), 1u);
  EXPECT_DOUBLE_EQ(l.scene->spheres[0].radius, 6.8);
  EXPECT_EQ(l.scene->spheres[0].center, (Vec3{15, 15, 15}));
  EXPECT_EQ(l.volume.value(l.volume.index(15, 15, 15)), 200);
  EXPECT_EQ(l.volume.value(l.volume.index(21, 15, 15)), 200);  // 6 voxels = 1.5 Å: inside
  EXPECT_EQ(l.volume.value(l.volume.index(22, 15, 15)), 0);    // 7 voxels = 1.75 Å: outside
  EXPECT_EQ(l.volume.value(l.volume.index(0, 0, 0)), 0);
  EXPECT_NEAR(l.origin[0], 5 - 15 * 0.25, 1e-12);
}

TEST(Molecule, BondsByCovalentRadiiAndFixedDims) {
  Molecule m;
  m.atoms = {{"C", {0, 0, 0}}, {"C", {1.54, 0, 0}}, {"C", {4.5, 0, 0}}};
  MoleculeGrid g;
  g.bonds = true;
  g.radius_scale = 0.3;
  g.dims = {64, 32, 32};
  const LoadedVolume l = voxelize_molecule(m, g, Volume::kDefaultMaxBytes, "m");
  EXPECT_EQ(l.volume.dims(), (Dims{64, 32, 32}));
  ASSERT_EQ(l.scene->cylinders.size(), 1u);  // 1.54 Å bonded, 2.96 Å not (0.76 + 0.76 + 0.45)
  EXPECT_NEAR(l.scene->cylinders[0].a[0], l.scene->spheres[0].center[0], 1e-12);
  EXPECT_NEAR(l.scene->spheres[2].center[0] - l.scene->spheres[0].center[0], 4.5 / l.spacing[0],
              1e-9);
}

TEST(Molecule, LoadVolumeReadsParamsAndRefusesUnknownOnes) {
  VolumeSource s;
  s.file = data_path("obabel_caffeine.pdb");
  s.params = {{"voxel", "0.5"}, {"bonds", "1"}, {"radius_scale", "0.3"}};
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.format, "pdb");
  EXPECT_EQ(l.spacing, (Vec3{0.5, 0.5, 0.5}));
  ASSERT_TRUE(l.scene);
  EXPECT_EQ(l.scene->spheres.size(), 24u);
  EXPECT_EQ(l.scene->cylinders.size(), 25u);  // caffeine's 25 bonds
  s.params = {{"voxle", "0.5"}};
  EXPECT_NE(error_of([&] { load_volume(s); }).find("unknown parameter 'voxle'"), std::string::npos);
  s.params = {{"voxel", "-1"}};
  EXPECT_NE(error_of([&] { load_volume(s); }).find("voxel=-1"), std::string::npos);
  s.params = {{"water", "1"}};
  s.file = data_path("obabel_caffeine.xyz");
  EXPECT_NE(error_of([&] { load_volume(s); }).find("unknown parameter 'water'"), std::string::npos);
}

// ---- Format detection and load_volume -------------------------------------------------------

TEST(LoadVolume, DetectsFormatsByExtensionThenContent) {
  TempDir dir;
  const std::string pairs[][2] = {{"unu_int16_gzip_big.nrrd", "nrrd"},
                                  {"nibabel_uint8.nii", "nifti"},
                                  {"nibabel_int16_scaled.nii.gz", "nifti"},
                                  {"obabel_caffeine.pdb", "pdb"},
                                  {"obabel_caffeine.xyz", "xyz"}};
  for (const auto& [name, format] : pairs) {
    EXPECT_EQ(detect_format(data_path(name), "", false), format) << name;
    const std::string copy = dir.file("noext_" + std::string(format));
    fs::copy_file(data_path(name), copy, fs::copy_options::overwrite_existing);
    EXPECT_EQ(detect_format(copy, "", false), format) << name << " by content";
  }
  EXPECT_EQ(detect_format(dir.file("noext_nrrd"), "nifti", false), "nifti");  // --format wins
  const std::string unknown = dir.write("mystery.bin", "just some bytes");
  EXPECT_NE(error_of([&] { detect_format(unknown, "", false); }).find("--format"),
            std::string::npos);
  EXPECT_EQ(detect_format(unknown, "", true), "raw");
  EXPECT_NE(error_of([&] { detect_format(unknown, "tiff", false); }).find("unknown format 'tiff'"),
            std::string::npos);
}

TEST(LoadVolume, RawGzipAndRawByName) {
  TempDir dir;
  std::string bytes;
  for (int i = 0; i < 24; ++i) bytes += static_cast<char>(i * 3);
  const std::string gz = dir.write("g_2x3x4_uint8.raw.gz", gzip(bytes));
  VolumeSource s;
  s.file = gz;
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.format, "raw");
  EXPECT_EQ(l.volume.dims(), (Dims{2, 3, 4}));
  EXPECT_EQ(l.volume.value(23), 69);
}

TEST(LoadVolume, OptionsThatDoNotApplyAreRefused) {
  VolumeSource s;
  s.file = data_path("nibabel_uint8.nii");
  s.dtype = DType::u16;
  EXPECT_NE(error_of([&] { load_volume(s); }).find("--dtype applies to raw"), std::string::npos);
  s.dtype.reset();
  s.dims = {4, 4, 4};
  EXPECT_NE(error_of([&] { load_volume(s); }).find("--resample"), std::string::npos);
  s.dims = {0, 0, 0};
  s.params = {{"x", "1"}};
  EXPECT_NE(error_of([&] { load_volume(s); }).find("nifti takes no parameters"), std::string::npos);
}

TEST(LoadVolume, NotesReachTheCallback) {
  VolumeSource s;
  s.file = data_path("unu_double_raw.nrrd");
  std::vector<std::string> seen;
  s.on_note = [&](const std::string& n) { seen.push_back(n); };
  load_volume(s);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(seen[0].find("float64 voxels stored as float32"), std::string::npos);
}

// ---- Bad input ------------------------------------------------------------------------------

TEST(BadInput, TruncatedFiles) {
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\nabc");
            }).find("truncated"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n");
            }).find("neither a 'data file' nor a blank line"),
            std::string::npos);
  const std::string gz = gzip("12345678");
  EXPECT_NE(error_of([&] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\n" +
                   gz.substr(0, gz.size() / 2));
            }).find("truncated"),
            std::string::npos);
  EXPECT_NE(error_of([] { nifti(nifti_bytes(NiftiSpec{}, "abc")); }).find("truncated"),
            std::string::npos);
  EXPECT_NE(error_of([] { nifti(nifti_bytes(NiftiSpec{}, "").substr(0, 200)); }).find("348-byte"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_xyz(as_bytes("3\ncomment\nC 0 0 0\n"), "xyz"); }).find("truncated"),
            std::string::npos);
  const std::string real =
      gzip(std::string(read_file_bytes(data_path("nibabel_uint8.nii"), 1 << 20).size(), 'x'));
  EXPECT_NE(error_of([&] { nifti(real.substr(0, real.size() - 10)); }).find("gzip"),
            std::string::npos);
}

TEST(BadInput, LyingHeaders) {
  // Sizes whose product overflows 64 bits.
  EXPECT_NE(error_of([] {
              nrrd(
                  "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4294967296 4294967296 "
                  "4294967296\nencoding: raw\n\nx");
            }).find("memory limit"),
            std::string::npos);
  // More data than the sizes give, and less.
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\nxy");
            }).find("lying header"),
            std::string::npos);
  EXPECT_NE(
      error_of([] {
        nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: gzip\n\n" + gzip("xy"));
      }).find("more than the 1 bytes"),
      std::string::npos);
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: float\ndimension: 3\nsizes: 1 1 2\nencoding: text\n\n1 2 3");
            }).find("more than the 2 values"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2\nencoding: raw\n\nxxxx");
            }).find("'dimension' is 3"),
            std::string::npos);
  NiftiSpec s;
  s.dim = {3, 32767, 32767, 32767, 1, 1, 1, 1};
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "12345678"), 1 << 20); }).find("memory limit"),
            std::string::npos);
  s.dim = {3, 2, 2, 2, 1, 1, 1, 1};
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "123456789")); }).find("lying header"),
            std::string::npos);
  s.bitpix = 16;
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "12345678")); }).find("bitpix 16 contradicts"),
            std::string::npos);
  s.bitpix = 8;
  s.vox_offset = 1e9f;
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "12345678")); }).find("truncated or lying"),
            std::string::npos);
  s.vox_offset = 100;
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "12345678")); }).find("inside the header"),
            std::string::npos);
  s.vox_offset = 352;
  s.dim = {4, 2, 2, 2, 3, 1, 1, 1};
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, std::string(24, 'x'))); }).find("4-D"),
            std::string::npos);
  // A real broken file: nifti_tool 3.0.1 swapped every header field but vox_offset.
  VolumeSource src;
  src.file = data_path("nifti_tool_swapped_bad_offset.nii");
  EXPECT_NE(error_of([&] { load_volume(src); }).find("vox_offset"), std::string::npos);
  EXPECT_NE(error_of([] { parse_xyz(as_bytes("-4\nx\n"), "xyz"); }).find("not an atom count"),
            std::string::npos);
}

TEST(BadInput, UnknownEncodingsTypesAndMagic) {
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: zstd\n\nx");
            }).find("unknown encoding 'zstd'"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\nx");
            }).find("bzip2"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: block\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\nx");
            }).find("unsupported type 'block'"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              nrrd("NRRD0004\ntype: short\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\nxx");
            }).find("no 'endian'"),
            std::string::npos);
  EXPECT_NE(error_of([] { nrrd("NRRD0004\ntype: uchar\ntype: uchar\n"); }).find("appears twice"),
            std::string::npos);
  EXPECT_NE(error_of([] { nrrd("PNG"); }).find("not a NRRD file"), std::string::npos);
  NiftiSpec s;
  s.datatype = 32;  // complex64
  s.bitpix = 64;
  EXPECT_NE(error_of([&] {
              nifti(nifti_bytes(s, std::string(64, 'x')));
            }).find("complex64 is not supported"),
            std::string::npos);
  s = NiftiSpec{};
  s.magic = "xx";
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "12345678")); }).find("ANALYZE"),
            std::string::npos);
  s = NiftiSpec{};
  s.sizeof_hdr = 540;
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, "12345678")); }).find("NIfTI-2"),
            std::string::npos);
}

TEST(BadInput, EmptyFiles) {
  TempDir dir;
  for (const char* name : {"e.nrrd", "e.nii", "e.pdb", "e.xyz", "e_1x1x1_uint8.raw", "e"}) {
    VolumeSource s;
    s.file = dir.write(name, "");
    const std::string e = error_of([&] { load_volume(s); });
    EXPECT_FALSE(e.empty()) << name;
    EXPECT_EQ(e.find('\n'), std::string::npos) << name << ": " << e;
  }
  EXPECT_NE(error_of([] { nifti(""); }).find("empty"), std::string::npos);
  EXPECT_NE(error_of([] { parse_pdb({}, "pdb"); }).find("empty"), std::string::npos);
}

TEST(BadInput, PdbGarbageCoordinates) {
  const std::string good =
      "ATOM      1  N   GLY A   1       1.000   1.000   1.000  1.00  0.00           N\n";
  const std::string bad =
      "ATOM      2  N   GLY A   1       1.000   1.0x0   1.000  1.00  0.00           N\n";
  const std::string e = error_of([&] { parse_pdb(as_bytes(good + bad), "pdb 't.pdb'"); });
  EXPECT_NE(e.find("line 2: bad y coordinate '1.0x0'"), std::string::npos) << e;
  EXPECT_NE(error_of([&] {
              parse_pdb(as_bytes("ATOM      1  N   GLY A   1       nan     1.000   1.000\n"), "p");
            }).find("bad x coordinate"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              parse_pdb(as_bytes("ATOM      1  N   GLY A   1       1.000\n"), "p");
            }).find("coordinates need 54"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_pdb(as_bytes("REMARK nothing here\n"), "p"); }).find("no ATOM"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              parse_xyz(as_bytes("1\nx\nC 0 zero 0\n"), "xyz");
            }).find("bad coordinate 'zero'"),
            std::string::npos);
}

TEST(BadInput, AbsurdDimsBeyondTheBudget) {
  // Each loader refuses from the header, before reading or allocating the data.
  const std::string e = error_of([] {
    nrrd(
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 2000 2000 2000\n"
        "endian: little\nencoding: gzip\n\n",
        1 << 20);
  });
  EXPECT_NE(e.find("memory limit"), std::string::npos) << e;
  NiftiSpec s;
  s.dim = {3, 1000, 1000, 1000, 1, 1, 1, 1};
  EXPECT_NE(error_of([&] { nifti(nifti_bytes(s, ""), 1 << 20); }).find("memory limit"),
            std::string::npos);
  Molecule m;
  m.atoms = {{"C", {0, 0, 0}}, {"C", {9000, 9000, 9000}}};
  MoleculeGrid g;
  g.voxel = 0.1;
  EXPECT_NE(error_of([&] { voxelize_molecule(m, g, 1 << 30, "m"); }).find("memory limit"),
            std::string::npos);
  VolumeSource src;
  src.file = data_path("unu_int16_gzip_big.nrrd");
  src.max_bytes = 100;  // the file is 306 bytes
  EXPECT_NE(error_of([&] { load_volume(src); }).find("memory limit"), std::string::npos);
  src.file = data_path("nibabel_uint8.nii");
  src.max_bytes = 1000;  // the file fits, the 120 voxels do; a resample to 100^3 does not
  src.resample = Dims{100, 100, 100};
  EXPECT_NE(error_of([&] { load_volume(src); }).find("memory limit"), std::string::npos);
  EXPECT_NE(
      error_of([] { gunzip(as_bytes(gzip(std::string(5000, 'a'))), 1000); }).find("memory limit"),
      std::string::npos);
}

// ---- Raw writer -----------------------------------------------------------------------------

TEST(RawWriter, OpenSciVisNamesAndNoOverwrite) {
  TempDir dir;
  Volume v({3, 2, 1}, DType::u16);
  v.set(5, 4242);
  EXPECT_EQ(raw_output_path(dir.file("a.raw"), "x", v), dir.file("a_3x2x1_uint16.raw"));
  EXPECT_EQ(raw_output_path(dir.file("b_3x2x1_uint16.raw"), "x", v),
            dir.file("b_3x2x1_uint16.raw"));
  EXPECT_EQ(raw_output_path(dir.file(""), "stem", v), dir.file("stem_3x2x1_uint16.raw"));
  EXPECT_NE(
      error_of([&] { raw_output_path(dir.file("b_3x2x2_uint16.raw"), "x", v); }).find("says 3x2x2"),
      std::string::npos);
  EXPECT_NE(error_of([&] { raw_output_path(dir.file("b.nrrd"), "x", v); }).find(".raw"),
            std::string::npos);
  const std::string path = dir.file("a_3x2x1_uint16.raw");
  write_raw_file(v, path, false);
  EXPECT_EQ(dir.count(), 1u);  // no temporary file left
  EXPECT_NE(error_of([&] { write_raw_file(v, path, false); }).find("--force"), std::string::npos);
  write_raw_file(v, path, true);
  const Volume back = load_raw(path, {3, 2, 1}, DType::u16);
  EXPECT_EQ(back.value(5), 4242);
  EXPECT_NE(error_of([&] {
              write_raw_file(v, dir.file("no/such/dir/x.raw"), false);
            }).find("cannot write"),
            std::string::npos);
}

// ---- The drc binary: one error line, a non-zero exit, no output file ------------------------

struct DrcRun {
  int status;
  std::string err;
};

DrcRun run_drc(const std::string& args, const TempDir& dir) {
  const std::string err_file = dir.file("stderr.txt");
  const std::string cmd = std::string(DRC_CLI_PATH) + " " + args + " >/dev/null 2>" + err_file;
  const int rc = std::system(cmd.c_str());
  std::ifstream in(err_file);
  std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(err_file);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, err};
}

TEST(Cli, BadInputGivesOneErrorLineAndNoOutput) {
  TempDir dir;
  const std::string bad_nrrd = dir.write(
      "bad.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 9 9 9\nencoding: raw\n\nabc");
  const std::string huge = dir.write(
      "huge.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4000 4000 4000\nencoding: raw\n\n");
  const std::string empty = dir.write("empty.nii", "");
  const std::string garbage =
      dir.write("g.pdb", "ATOM      1  N   GLY A   1       1.000   abc     1.000\n");
  const std::string cases[] = {
      "convert " + bad_nrrd + " " + dir.file("out.raw"),
      "convert " + huge + " " + dir.file("out.raw") + " --max-memory 1",
      "convert " + empty + " " + dir.file("out.raw"),
      "convert " + garbage + " " + dir.file("out.raw"),
      "render --volume " + bad_nrrd + " --dir 1,2,3 --out " + dir.file("out.png"),
      "montage --volume " + garbage + " --out " + dir.file("out.png"),
      "convert --scene cloud --dims 16 --param fill=2 " + dir.file("out.raw"),
      "convert --scene cloud --dims 16 --param fil=0.2 " + dir.file("out.raw"),
      "convert " + data_path("nibabel_uint8.nii") + " " + dir.file("out.raw") + " --resample 0,1,1",
      "convert " + data_path("nibabel_uint8.nii") + " " + dir.file("out.raw") + " --filter cubic",
      "convert " + data_path("nibabel_uint8.nii") + " " + dir.file("out.nii"),
  };
  for (const auto& args : cases) {
    const DrcRun r = run_drc(args, dir);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("drc: error: ", 0), 0u) << args << "\n" << r.err;
  }
  EXPECT_EQ(dir.count(), 4u);  // the four inputs, nothing written
}

TEST(Cli, ConvertWritesOpenSciVisNamesAndRefusesOverwrite) {
  TempDir dir;
  const std::string in = data_path("unu_int16_gzip_big.nrrd");
  EXPECT_EQ(run_drc("convert " + in + " " + dir.file("ct.raw"), dir).status, 0);
  const std::string out = dir.file("ct_5x4x3_float32.raw");
  ASSERT_TRUE(fs::exists(out));
  const Volume v = load_raw(out, {5, 4, 3}, DType::f32);
  expect_values(v, sample_a);
  const DrcRun again = run_drc("convert " + in + " " + dir.file("ct.raw"), dir);
  EXPECT_NE(again.status, 0);
  EXPECT_NE(again.err.find("--force"), std::string::npos);
  EXPECT_EQ(run_drc("convert " + in + " " + dir.file("ct.raw") + " --force", dir).status, 0);
  EXPECT_EQ(
      run_drc("convert " + in + " " + dir.file("") + " --resample 10,8,6 --filter nearest", dir)
          .status,
      0);
  EXPECT_TRUE(fs::exists(dir.file("unu_int16_gzip_big_10x8x6_float32.raw")));
  const DrcRun ds = run_drc("datasets", dir);
  EXPECT_EQ(ds.status, 0);
}

}  // namespace
}  // namespace drc
