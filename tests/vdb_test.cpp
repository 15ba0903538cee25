// OpenVDB volumes (issue 18): a float grid written here loads as the same voxels (densified over
// its active box, voxel size as spacing) and renders like the raw data; a bool grid becomes 0/1;
// bad files are refused with one line. Skipped in builds without OpenVDB.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "harness/io/load_vdb.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"

namespace drc {
namespace {

namespace fs = std::filesystem;

Volume ball(bool everywhere) {
  Volume v({14, 12, 8}, DType::f32);
  auto* p = static_cast<float*>(v.raw_bytes());
  std::size_t i = 0;
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 14; ++x, ++i) {
        const double r2 = (x - 6.5) * (x - 6.5) + (y - 5.5) * (y - 5.5) + 4 * (z - 3.5) * (z - 3.5);
        p[i] = (r2 < 25 ? 100.0f + static_cast<float>(x) : 0.0f) + (everywhere ? 0.5f : 0.0f);
      }
  return v;
}

TEST(Vdb, FloatGridLoadsAndRendersLikeTheRawData) {
  if (!have_openvdb()) GTEST_SKIP() << "built without OpenVDB";
  const fs::path dir = fs::temp_directory_path() / ("drc_vdb_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Volume raw = ball(true);
  const std::string path = (dir / "ball.vdb").string();
  write_vdb(path, raw, {1, 1, 2}, false, {-5, 3, 100});
  VolumeSource src;
  src.file = path;
  const LoadedVolume v = load_volume(src);
  EXPECT_EQ(v.format, "vdb");
  ASSERT_EQ(v.volume.dims(), raw.dims());
  ASSERT_EQ(v.volume.dtype(), DType::f32);
  EXPECT_EQ(std::memcmp(v.volume.raw_bytes(), raw.raw_bytes(), raw.voxel_count() * 4), 0);
  EXPECT_EQ(v.spacing, (Vec3{1, 1, 2}));
  EXPECT_TRUE(v.spacing_applies);

  RenderParams params;
  params.threshold = 50;
  const View view(raw.dims(), grid_direction(IVec3{3, -5, 7}, v.render_spacing(), 1024),
                  v.render_spacing());
  const Screen screen = make_screen(view, 32);
  const Frame a = render_frame(find_kernel("fr_ray"), {v.volume, view, screen, params}, {});
  const Frame b = render_frame(find_kernel("fr_ray"), {raw, view, screen, params}, {});
  EXPECT_EQ(a.rays.depth, b.rays.depth);
  EXPECT_EQ(a.screen.shade, b.screen.shade);

  // A bool grid: the active box of the ball, 0/1 voxels.
  const std::string bpath = (dir / "ball_bool.vdb").string();
  write_vdb(bpath, ball(false), {1, 1, 1}, true);
  src.file = bpath;
  const LoadedVolume bv = load_volume(src);
  EXPECT_EQ(bv.volume.dtype(), DType::u8);
  std::uint64_t ones = 0, expected = 0;
  for (std::uint64_t i = 0; i < bv.volume.voxel_count(); ++i) ones += bv.volume.value(i) == 1;
  const Volume f = ball(false);
  for (std::uint64_t i = 0; i < f.voxel_count(); ++i) expected += f.value(i) >= 1;
  EXPECT_EQ(ones, expected);
  EXPECT_LT(bv.volume.voxel_count(), f.voxel_count());  // cropped to the active box

  // Bad input: not a VDB, a missing grid name, the memory budget.
  const std::string bad = (dir / "bad.vdb").string();
  std::ofstream(bad) << "not a vdb file";
  src.file = bad;
  EXPECT_THROW(load_volume(src), std::exception);
  src.file = path;
  src.params["grid"] = "nothere";
  try {
    load_volume(src);
    ADD_FAILURE() << "missing grid accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("density"), std::string::npos) << e.what();
  }
  src.params.clear();
  src.max_bytes = 1000;
  EXPECT_THROW(load_volume(src), std::exception);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace drc
