// The loaders' encodings crossed with their options: a loader that honours an option under one
// encoding and ignores it under another (NRRD `byte skip` read for raw but not after gzip
// inflation: `XY\1\2\3\4` with skip 2 must give 1 2 3 4, not 88 89 1 2) reads the wrong bytes
// silently, so every combination is written here byte by byte from the specs and read back.
//
// - NRRD: encodings raw, gzip, hex, text x line skip 0/1 x byte skip 0/2 x uint8 / uint16 little /
//   uint16 big x attached / detached data; byte skip -1 (raw only) attached and detached.
// - NIfTI-1: .nii and .nii.gz x both byte orders x vox_offset 352 / 400 x scaling off / on.
// - raw: .raw and .raw.gz x uint8 / uint16 / float32 x dims from the name / from the options.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "harness/io/load_common.hpp"
#include "harness/io/load_nifti.hpp"
#include "harness/io/load_nrrd.hpp"
#include "harness/io/volume_source.hpp"
#include "tests/support/bytes.hpp"

namespace drc {
namespace {

using test::as_bytes;
using test::gzip;

namespace fs = std::filesystem;

// The samples of a 2x1x2 volume in a type's bytes (the Volume's value of each).
struct Samples {
  const char* type;  // NRRD type name
  int size;          // bytes per sample
  bool big;          // byte order of the stored bytes
  std::vector<double> values;
};

std::string sample_bytes(const Samples& s) {
  std::string out;
  for (double v : s.values) {
    const auto u = static_cast<std::uint32_t>(v);
    for (int b = 0; b < s.size; ++b) {
      const int shift = 8 * (s.big ? s.size - 1 - b : b);
      out += static_cast<char>((u >> shift) & 0xff);
    }
  }
  return out;
}

std::string hex_of(const std::string& bytes) {
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    out += fmt::format("{:02x}{}", static_cast<unsigned char>(bytes[i]), i % 2 ? "\n" : " ");
  }
  return out;
}

std::string text_of(const Samples& s) {
  std::string out;
  for (double v : s.values) out += fmt::format("{} ", v);
  return out + "\n";
}

TEST(LoaderMatrix, NrrdEncodingsTimesSkipsTypesAndDetachedData) {
  const Samples types[] = {{"uint8", 1, false, {1, 2, 3, 4}},
                           {"uint16", 2, false, {258, 1027, 65535, 7}},
                           {"uint16", 2, true, {258, 1027, 65535, 7}}};
  int checked = 0;
  for (const char* encoding : {"raw", "gzip", "hex", "text"}) {
    for (const Samples& t : types) {
      for (int line_skip : {0, 1}) {
        for (int byte_skip : {0, 2}) {
          for (bool detached : {false, true}) {
            // The skipped bytes are 'X', 'Y'; for gzip they are inside the compressed stream
            // (byte skip counts decompressed bytes), the skipped lines outside it.
            const std::string skipped_bytes = std::string("XY").substr(0, byte_skip);
            std::string payload;
            const std::string enc = encoding;
            if (enc == "raw") payload = skipped_bytes + sample_bytes(t);
            if (enc == "gzip") payload = gzip(skipped_bytes + sample_bytes(t));
            if (enc == "hex") payload = skipped_bytes + hex_of(sample_bytes(t));
            if (enc == "text") payload = skipped_bytes + text_of(t);
            std::string data;
            for (int l = 0; l < line_skip; ++l) data += "a skipped line\n";
            data += payload;
            std::string header = fmt::format(
                "NRRD0005\ntype: {}\ndimension: 3\nsizes: 2 1 2\nencoding: {}\n", t.type, encoding);
            if (t.size > 1) header += t.big ? "endian: big\n" : "endian: little\n";
            if (line_skip) header += fmt::format("line skip: {}\n", line_skip);
            if (byte_skip) header += fmt::format("byte skip: {}\n", byte_skip);
            LoadOptions opt;
            opt.path = "matrix.nhdr";
            std::string file;
            if (detached) {
              file = header + "data file: matrix.data\n";
              opt.read_companion = [&](const std::string& name, std::uint64_t) {
                EXPECT_EQ(name, "matrix.data");
                const ByteSpan b = as_bytes(data);
                return Bytes(b.begin(), b.end());
              };
            } else {
              file = header + "\n" + data;
            }
            const std::string where = fmt::format(
                "encoding {} type {} {} line skip {} byte skip {} {}", encoding, t.type,
                t.big ? "big" : "little", line_skip, byte_skip, detached ? "detached" : "attached");
            LoadedVolume l;
            try {
              l = parse_nrrd(as_bytes(file), opt);
            } catch (const std::exception& e) {
              ADD_FAILURE() << where << ": " << e.what();
              continue;
            }
            ASSERT_EQ(l.volume.dims(), (Dims{2, 1, 2})) << where;
            for (std::size_t i = 0; i < 4; ++i) {
              EXPECT_EQ(l.volume.value(i), t.values[i]) << where << " voxel " << i;
            }
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_EQ(checked, 4 * 3 * 2 * 2 * 2);
}

TEST(LoaderMatrix, NrrdGzipByteSkipCountsDecompressedBytes) {
  // The replay: `XY\1\2\3\4` gzipped, byte skip 2: 1 2 3 4 (a loader ignoring the skip
  // after inflation reads 88 89 1 2).
  const std::string file =
      "NRRD0005\ntype: uint8\ndimension: 3\nsizes: 2 1 2\nencoding: gzip\n"
      "byte skip: 2\n\n" +
      gzip(std::string("XY\x01\x02\x03\x04", 6));
  LoadOptions opt;
  opt.path = "skip.nrrd";
  const LoadedVolume l = parse_nrrd(as_bytes(file), opt);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(l.volume.value(i), static_cast<double>(i + 1));
}

TEST(LoaderMatrix, NrrdByteSkipMinusOneReadsTheLastBytes) {
  for (bool detached : {false, true}) {
    const std::string data = std::string("anything at all before") + "\x05\x06\x07\x08";
    std::string header =
        "NRRD0005\ntype: uint8\ndimension: 3\nsizes: 2 2 1\nencoding: raw\nbyte skip: -1\n";
    LoadOptions opt;
    opt.path = "tail.nhdr";
    std::string file = header + "\n" + data;
    if (detached) {
      file = header + "data file: tail.raw\n";
      opt.read_companion = [&](const std::string&, std::uint64_t) {
        const ByteSpan b = as_bytes(data);
        return Bytes(b.begin(), b.end());
      };
    }
    const LoadedVolume l = parse_nrrd(as_bytes(file), opt);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(l.volume.value(i), static_cast<double>(5 + i)) << (detached ? "detached" : "");
    }
  }
}

// A NIfTI-1 header written field by field from nifti1.h, data at vox_offset.
std::string nifti_file(bool big, float vox_offset, float slope, float inter,
                       const std::string& data) {
  std::string h(static_cast<std::size_t>(vox_offset), '\0');
  auto put = [&](std::size_t off, const void* p, std::size_t n) {
    std::memcpy(h.data() + off, p, n);
    if (big)
      std::reverse(h.begin() + static_cast<long>(off), h.begin() + static_cast<long>(off + n));
  };
  const std::int32_t sizeof_hdr = 348;
  const std::array<std::int16_t, 8> dim{3, 2, 1, 2, 1, 1, 1, 1};
  const std::int16_t datatype = 512, bitpix = 16;  // uint16
  const std::array<float, 8> pixdim{1, 1, 1, 1, 1, 1, 1, 1};
  put(0, &sizeof_hdr, 4);
  for (std::size_t i = 0; i < 8; ++i) put(40 + 2 * i, &dim[i], 2);
  put(70, &datatype, 2);
  put(72, &bitpix, 2);
  for (std::size_t i = 0; i < 8; ++i) put(76 + 4 * i, &pixdim[i], 4);
  put(108, &vox_offset, 4);
  put(112, &slope, 4);
  put(116, &inter, 4);
  std::memcpy(h.data() + 344, "n+1", 4);
  return h + data;
}

TEST(LoaderMatrix, NiftiCompressionTimesByteOrderOffsetAndScaling) {
  const Samples stored[] = {{"uint16", 2, false, {258, 1027, 300, 7}},
                            {"uint16", 2, true, {258, 1027, 300, 7}}};
  int checked = 0;
  for (const Samples& s : stored) {
    for (float vox_offset : {352.0f, 400.0f}) {
      for (bool scaled : {false, true}) {
        for (bool gz : {false, true}) {
          const float slope = scaled ? 2.0f : 0.0f, inter = scaled ? 1.0f : 0.0f;
          std::string file = nifti_file(s.big, vox_offset, slope, inter, sample_bytes(s));
          if (gz) file = gzip(file);
          LoadOptions opt;
          opt.path = gz ? "m.nii.gz" : "m.nii";
          const std::string where =
              fmt::format("{} {} vox_offset {} {}", gz ? "nii.gz" : "nii", s.big ? "big" : "little",
                          vox_offset, scaled ? "scaled 2x+1" : "unscaled");
          LoadedVolume l;
          try {
            l = parse_nifti(as_bytes(file), opt);
          } catch (const std::exception& e) {
            ADD_FAILURE() << where << ": " << e.what();
            continue;
          }
          ASSERT_EQ(l.volume.dims(), (Dims{2, 1, 2})) << where;
          for (std::size_t i = 0; i < 4; ++i) {
            const double expected = scaled ? 2 * s.values[i] + 1 : s.values[i];
            EXPECT_EQ(l.volume.value(i), expected) << where << " voxel " << i;
          }
          ++checked;
        }
      }
    }
  }
  EXPECT_EQ(checked, 16);
}

TEST(LoaderMatrix, RawCompressionTimesTypesAndDimsSource) {
  char tmpl[] = "/tmp/drc_matrix_XXXXXX";
  const std::string dir = ::mkdtemp(tmpl);
  struct Type {
    const char* name;
    DType dtype;
    std::string bytes;
    std::vector<double> values;
  };
  float f[4] = {0.5f, -2.0f, 1e6f, 3.25f};
  const Type types[] = {{"uint8", DType::u8, std::string("\x01\x02\x03\xff", 4), {1, 2, 3, 255}},
                        {"uint16",
                         DType::u16,
                         std::string("\x02\x01\x03\x04\xff\xff\x07\x00", 8),
                         {258, 1027, 65535, 7}},
                        {"float32",
                         DType::f32,
                         std::string(reinterpret_cast<const char*>(f), 16),
                         {0.5, -2.0, 1e6, 3.25}}};
  int checked = 0;
  for (const Type& t : types) {
    for (bool gz : {false, true}) {
      for (bool from_name : {false, true}) {
        const std::string name = from_name ? fmt::format("vol_2x1x2_{}.raw", t.name) : "vol.raw";
        const std::string path = dir + "/" + name + (gz ? ".gz" : "");
        std::ofstream(path, std::ios::binary) << (gz ? gzip(t.bytes) : t.bytes);
        VolumeSource s;
        s.file = path;
        if (!from_name) {
          s.format = "raw";
          s.dims = {2, 1, 2};
          s.dtype = t.dtype;
        }
        const std::string where = fmt::format("{} {} dims {}", t.name, gz ? "raw.gz" : "raw",
                                              from_name ? "from the name" : "from the options");
        LoadedVolume l;
        try {
          l = load_volume(s);
        } catch (const std::exception& e) {
          ADD_FAILURE() << where << ": " << e.what();
          continue;
        }
        EXPECT_EQ(l.volume.dtype(), t.dtype) << where;
        ASSERT_EQ(l.volume.dims(), (Dims{2, 1, 2})) << where;
        for (std::size_t i = 0; i < 4; ++i) {
          EXPECT_EQ(l.volume.value(i), t.values[i]) << where << " voxel " << i;
        }
        ++checked;
      }
    }
  }
  fs::remove_all(dir);
  EXPECT_EQ(checked, 12);
}

}  // namespace
}  // namespace drc
