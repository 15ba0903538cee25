// MetaImage (.mha/.mhd, issue 18): a small file of each kind loads to the same voxels as the raw
// data and renders the same image with its spacing; bad input is refused with one line, like the
// NRRD loader's cases.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "harness/io/load_metaimage.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"

namespace drc {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("drc_mha_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& bytes) const {
    const fs::path p = path / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
};

// 12 x 10 x 6 uint16 ball, little-endian bytes.
std::string ball_bytes(bool big_endian = false) {
  std::string out;
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 12; ++x) {
        const double r2 = (x - 5.5) * (x - 5.5) + (y - 4.5) * (y - 4.5) + 4 * (z - 2.5) * (z - 2.5);
        const auto v = static_cast<std::uint16_t>(r2 < 20 ? 1000 + 7 * x : 0);
        const char lo = static_cast<char>(v & 0xff), hi = static_cast<char>(v >> 8);
        out += big_endian ? hi : lo;
        out += big_endian ? lo : hi;
      }
  return out;
}

const char* kHeader =
    "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 0 0 0\n"
    "ElementSpacing = 1 1 2\nDimSize = 12 10 6\nElementType = MET_USHORT\n";

LoadedVolume load(const std::string& path) {
  VolumeSource src;
  src.file = path;
  return load_volume(src);
}

TEST(MetaImage, AttachedDetachedAndCompressedEqualTheRawData) {
  TempDir dir;
  const std::string raw = ball_bytes();
  const std::string raw_path = dir.write("ball_12x10x6_uint16.raw", raw);
  const std::string mha =
      dir.write("ball.mha", std::string(kHeader) + "ElementDataFile = LOCAL\n" + raw);
  dir.write("ball_data.raw", raw);
  const std::string mhd =
      dir.write("ball.mhd", std::string(kHeader) + "ElementDataFile = ball_data.raw\n");
  uLongf zsize = compressBound(raw.size());
  std::string z(zsize, '\0');
  ASSERT_EQ(compress(reinterpret_cast<Bytef*>(z.data()), &zsize,
                     reinterpret_cast<const Bytef*>(raw.data()), raw.size()),
            Z_OK);
  z.resize(zsize);
  std::string zheader = kHeader;
  zheader.replace(zheader.find("CompressedData = False"), 22, "CompressedData = True");
  const std::string mhaz =
      dir.write("ballz.mha", zheader + "CompressedDataSize = " + std::to_string(zsize) +
                                 "\nElementDataFile = LOCAL\n" + z);
  std::string big = kHeader;
  big.replace(big.find("MSB = False"), 11, "MSB = True");
  const std::string mhab =
      dir.write("ballbig.mha", big + "ElementDataFile = LOCAL\n" + ball_bytes(true));

  const LoadedVolume reference = load(raw_path);
  for (const std::string& p : {mha, mhd, mhaz, mhab}) {
    const LoadedVolume v = load(p);
    EXPECT_EQ(v.format, "metaimage") << p;
    ASSERT_EQ(v.volume.dims(), reference.volume.dims()) << p;
    ASSERT_EQ(v.volume.dtype(), DType::u16) << p;
    EXPECT_EQ(std::memcmp(v.volume.raw_bytes(), reference.volume.raw_bytes(), raw.size()), 0) << p;
    EXPECT_EQ(v.spacing, (Vec3{1, 1, 2})) << p;
    EXPECT_TRUE(v.spacing_applies) << p;
  }
  // It renders like the raw data given the same spacing.
  const LoadedVolume m = load(mha);
  RenderParams params;
  params.threshold = 500;
  const View view(m.volume.dims(), grid_direction(IVec3{3, 5, 7}, m.render_spacing(), 1024),
                  m.render_spacing());
  const Screen screen = make_screen(view, 32);
  const Frame a = render_frame(find_kernel("fr_ray"), {m.volume, view, screen, params}, {});
  const Frame b = render_frame(find_kernel("fr_ray"), {reference.volume, view, screen, params}, {});
  EXPECT_EQ(a.screen.shade, b.screen.shade);
  EXPECT_EQ(a.rays.depth, b.rays.depth);
}

TEST(MetaImage, RefusesBadInput) {
  TempDir dir;
  const std::string raw = ball_bytes();
  auto refused = [&](const std::string& name, const std::string& contents,
                     const std::string& needle) {
    const std::string p = dir.write(name, contents);
    try {
      load(p);
      ADD_FAILURE() << name << " accepted";
    } catch (const std::exception& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(needle), std::string::npos) << name << ": " << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << name << ": one line";
    }
  };
  const std::string h = kHeader;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = h;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  refused("short.mha", h + "ElementDataFile = LOCAL\n" + raw.substr(10), "truncated");
  refused("long.mha", h + "ElementDataFile = LOCAL\n" + raw + "xx", "lying");
  refused("nodata.mha", h, "ElementDataFile");
  refused("ndims.mha", with("NDims = 3", "NDims = 4") + "ElementDataFile = LOCAL\n", "NDims");
  refused("dimsize.mha", with("DimSize = 12 10 6", "DimSize = 12 10") + "ElementDataFile = LOCAL\n",
          "DimSize");
  refused("neg.mha", with("DimSize = 12 10 6", "DimSize = 12 -10 6") + "ElementDataFile = LOCAL\n",
          "DimSize");
  refused("type.mha", with("MET_USHORT", "MET_RGB") + "ElementDataFile = LOCAL\n", "ElementType");
  refused("ascii.mha",
          with("BinaryData = True", "BinaryData = False") + "ElementDataFile = LOCAL\n",
          "BinaryData");
  refused("twice.mha", h + "NDims = 3\nElementDataFile = LOCAL\n" + raw, "twice");
  refused("list.mhd", h + "ElementDataFile = LIST\n", "lists");
  refused("pattern.mhd", h + "ElementDataFile = slice%03d.raw 1 6 1\n", "pattern");
  refused("missing.mhd", h + "ElementDataFile = nothere.raw\n", "nothere.raw");
  refused("huge.mha",
          with("DimSize = 12 10 6", "DimSize = 100000 100000 100000") + "ElementDataFile = LOCAL\n",
          "");
  refused(
      "oblique.mha",
      with("TransformMatrix = 1 0 0 0 1 0 0 0 1", "TransformMatrix = 0.8 0.6 0 -0.6 0.8 0 0 0 1") +
          "ElementDataFile = LOCAL\n" + raw,
      "oblique");
  refused("channels.mha", h + "ElementNumberOfChannels = 3\nElementDataFile = LOCAL\n" + raw,
          "channels");
  std::string bad_z = with("CompressedData = False", "CompressedData = True");
  refused("badz.mha", bad_z + "ElementDataFile = LOCAL\nnot zlib at all", "metaimage");
  refused("garbage.mha", "ObjectType = Image\n\x01\x02\x03 binary\n", "Key = Value");
  // The parser alone, from memory: detached data cannot be read without a companion reader.
  const std::string mhd = h + "ElementDataFile = ball_data.raw\n";
  LoadOptions opt;
  opt.path = "mem.mhd";
  EXPECT_THROW(
      parse_metaimage(ByteSpan(reinterpret_cast<const std::byte*>(mhd.data()), mhd.size()), opt),
      LoadError);
}

}  // namespace
}  // namespace drc
