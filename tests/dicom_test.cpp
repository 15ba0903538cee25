// DICOM series (issue 18): a small MR series written here through GDCM loads as the same voxels
// with its spacing and renders like the raw data; bad directories are refused with one line.
// Skipped in builds without GDCM.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "harness/io/load_dicom.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"

namespace drc {
namespace {

namespace fs = std::filesystem;

TEST(Dicom, SeriesLoadsAndRendersLikeTheRawData) {
  if (!have_gdcm()) GTEST_SKIP() << "built without GDCM";
  const fs::path dir = fs::temp_directory_path() / ("drc_dicom_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  Volume raw({16, 12, 7}, DType::u16);
  auto* p = static_cast<std::uint16_t*>(raw.raw_bytes());
  std::size_t i = 0;
  for (int z = 0; z < 7; ++z)
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 16; ++x, ++i) {
        const double r2 = (x - 7.5) * (x - 7.5) + (y - 5.5) * (y - 5.5) + 6 * (z - 3) * (z - 3);
        p[i] = static_cast<std::uint16_t>(r2 < 30 ? 900 + 13 * x + y : 3);
      }
  write_dicom_series((dir / "series").string(), raw, {0.8, 0.8, 2.5});
  VolumeSource src;
  src.file = (dir / "series").string();
  const LoadedVolume v = load_volume(src);
  EXPECT_EQ(v.format, "dicom");
  ASSERT_EQ(v.volume.dims(), raw.dims());
  ASSERT_EQ(v.volume.dtype(), DType::u16);
  EXPECT_EQ(std::memcmp(v.volume.raw_bytes(), raw.raw_bytes(), raw.voxel_count() * 2), 0);
  EXPECT_NEAR(v.spacing[0], 0.8, 1e-9);
  EXPECT_NEAR(v.spacing[2], 2.5, 1e-6);
  EXPECT_TRUE(v.spacing_applies);

  RenderParams params;
  params.threshold = 500;
  const View view(raw.dims(), grid_direction(IVec3{3, 5, -7}, v.render_spacing(), 1024),
                  v.render_spacing());
  const Screen screen = make_screen(view, 32);
  const Frame a = render_frame(find_kernel("fr_ray"), {v.volume, view, screen, params}, {});
  const Frame b = render_frame(find_kernel("fr_ray"), {raw, view, screen, params}, {});
  EXPECT_EQ(a.rays.depth, b.rays.depth);

  // Bad input: an empty directory, a stray non-DICOM file among the slices.
  fs::create_directories(dir / "empty");
  src.file = (dir / "empty").string();
  EXPECT_THROW(load_volume(src), std::exception);
  std::ofstream(dir / "series" / "zz_notes.txt") << "not dicom";
  src.file = (dir / "series").string();
  try {
    load_volume(src);
    ADD_FAILURE() << "a stray file was accepted";
  } catch (const std::exception& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace drc
