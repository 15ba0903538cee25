// PFM orientation. The PFM format stores rows bottom to top; `drc render --ray-image` must write
// the ray image so that a viewer shows row r from the top as k1 = k1_min + r and column c as
// k2 = k2_min + c. Checked on the bytes of the file (independently of read_pfm), through read_pfm,
// and end to end on the drc binary against an in-process render of the same scene and view.
#include "harness/io/image_io.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            fmt::format("drc_image_io_test_{}_{}", getpid(),
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Parses the PFM by hand: header, then the rows in file order (file row 0 = bottom of the image).
struct RawPfm {
  int width = 0, height = 0;
  std::vector<std::vector<float>> file_rows;
};
RawPfm parse_pfm_bytes(const std::string& bytes) {
  RawPfm out;
  std::size_t pos = 0;
  auto token = [&] {
    while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    const std::size_t start = pos;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    return bytes.substr(start, pos - start);
  };
  EXPECT_EQ(token(), "Pf");
  out.width = std::stoi(token());
  out.height = std::stoi(token());
  EXPECT_LT(std::stod(token()), 0.0) << "scale must be negative (little-endian)";
  ++pos;  // the single whitespace byte after the scale
  const std::size_t row_bytes = sizeof(float) * static_cast<std::size_t>(out.width);
  EXPECT_EQ(bytes.size() - pos, row_bytes * static_cast<std::size_t>(out.height)) << "data size";
  for (int r = 0; r < out.height && pos + row_bytes <= bytes.size(); ++r, pos += row_bytes) {
    std::vector<float> row(static_cast<std::size_t>(out.width));
    std::memcpy(row.data(), bytes.data() + pos, row_bytes);
    out.file_rows.push_back(row);
  }
  return out;
}

TEST(Pfm, WritesRowsBottomToTopAndReadsThemBack) {
  TempDir dir;
  const int width = 5, height = 3;
  std::vector<float> values(width * height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      values[static_cast<std::size_t>(y * width + x)] = 10.0f * y + x - 0.5f;
  }
  const fs::path p = dir.path() / "a.pfm";
  write_pfm(p.string(), width, height, values);
  const std::string bytes = read_bytes(p);
  ASSERT_EQ(bytes.substr(0, 3), "Pf\n");
  const RawPfm raw = parse_pfm_bytes(bytes);
  ASSERT_EQ(raw.width, width);
  ASSERT_EQ(raw.height, height);
  ASSERT_EQ(raw.file_rows.size(), 3u);
  for (int fr = 0; fr < height; ++fr) {
    const int top_row = height - 1 - fr;  // file row 0 is the bottom row of the image
    for (int x = 0; x < width; ++x) {
      EXPECT_EQ(raw.file_rows[static_cast<std::size_t>(fr)][static_cast<std::size_t>(x)],
                values[static_cast<std::size_t>(top_row * width + x)])
          << "file row " << fr << " column " << x;
    }
  }
  int w = 0, h = 0;
  const std::vector<float> back = read_pfm(p.string(), w, h);
  EXPECT_EQ(w, width);
  EXPECT_EQ(h, height);
  EXPECT_EQ(back, values);
  EXPECT_FALSE(fs::exists(p.string() + ".tmp"));
}

TEST(Pfm, RefusesSizeMismatchAndBadFiles) {
  TempDir dir;
  EXPECT_THROW(write_pfm((dir.path() / "b.pfm").string(), 3, 2, std::vector<float>(5)),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.path() / "b.pfm"));
  std::ofstream(dir.path() / "c.pfm") << "P6\n3 2\n255\n";
  int w = 0, h = 0;
  EXPECT_THROW(read_pfm((dir.path() / "c.pfm").string(), w, h), std::runtime_error);
  std::ofstream(dir.path() / "d.pfm", std::ios::binary) << "Pf\n3 2\n-1.0\n"
                                                        << std::string(8, '\0');
  EXPECT_THROW(read_pfm((dir.path() / "d.pfm").string(), w, h), std::runtime_error);
}

fs::path drc_binary() {
  if (const char* env = std::getenv("DRC_BIN")) return env;
  // The test binary is <build>/tests/drc_tests, the CLI <build>/drc.
  return fs::read_symlink("/proc/self/exe").parent_path().parent_path() / "drc";
}

// `drc render --ray-image` end to end: the file a viewer displays has row r = k1_min + r from
// the top and column c = k2_min + c, values the discrete depths of the in-process ray image.
TEST(Pfm, CliRayImageOrientation) {
  const fs::path drc = drc_binary();
  ASSERT_TRUE(fs::exists(drc)) << drc << " not found: build the drc target or set DRC_BIN";
  TempDir dir;
  struct Case {
    Dims dims;
    IVec3 d;
  };
  for (const Case& c : {Case{{20, 24, 28}, {3, -2, 5}}, Case{{26, 18, 22}, {-9, 4, -2}},
                        Case{{16, 30, 20}, {1, 7, 3}}}) {
    const std::string ctx = fmt::format("scene c60 seed 1 dims {}x{}x{} dir ({},{},{})", c.dims[0],
                                        c.dims[1], c.dims[2], c.d[0], c.d[1], c.d[2]);
    const fs::path out = dir.path() / "rays.pfm";
    const std::string cmd = fmt::format(
        "'{}' render --scene c60 --dims {},{},{} --seed 1 --dir {},{},{} --threshold 1 --ray-image "
        "'{}' "
        ">/dev/null 2>&1",
        drc.string(), c.dims[0], c.dims[1], c.dims[2], c.d[0], c.d[1], c.d[2], out.string());
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << ctx << ": " << cmd;

    const Volume volume = voxelize(make_scene("c60", c.dims, 1), c.dims);
    const View view(c.dims, c.d);
    const Screen screen = make_screen(view);
    RenderParams params;
    params.threshold = 1.0;
    const Frame frame = render_frame(find_kernel("fr_ray"), {volume, view, screen, params}, {});
    const RayImage& img = frame.rays;
    ASSERT_GT(frame.counters.rays_hit, 0u) << ctx;

    int w = 0, h = 0;
    const std::vector<float> pfm = read_pfm(out.string(), w, h);
    ASSERT_EQ(w, view.k2_count()) << ctx << ": width must be the k2 count";
    ASSERT_EQ(h, view.k1_count()) << ctx << ": height must be the k1 count";
    const RawPfm raw = parse_pfm_bytes(read_bytes(out));
    ASSERT_EQ(raw.file_rows.size(), static_cast<std::size_t>(h)) << ctx;
    // The test can tell a flip: the depth image is not symmetric top to bottom.
    bool asymmetric = false;
    for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
      const std::int64_t mirror = view.k1_min() + view.k1_max() - k1;
      for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
        asymmetric = asymmetric || img.depth[img.at(k1, k2)] != img.depth[img.at(mirror, k2)];
      }
    }
    ASSERT_TRUE(asymmetric) << ctx;
    int bad = 0;
    for (int r = 0; r < h && bad < 3; ++r) {
      for (int col = 0; col < w && bad < 3; ++col) {
        const std::int64_t k1 = view.k1_min() + r, k2 = view.k2_min() + col;
        const auto expected = static_cast<float>(img.depth[img.at(k1, k2)]);
        const float shown = pfm[static_cast<std::size_t>(r) * w + col];
        const float in_file =
            raw.file_rows[static_cast<std::size_t>(h - 1 - r)][static_cast<std::size_t>(col)];
        if (shown != expected || in_file != expected) {
          ++bad;
          ADD_FAILURE() << ctx << ": displayed row " << r << " column " << col << " (ray (" << k1
                        << "," << k2 << ")) read_pfm " << shown << " file " << in_file
                        << " expected depth " << expected;
        }
      }
    }
  }
}

}  // namespace
}  // namespace drc
