// Resampling: exact cases of each filter (identity, constants, integer-factor box means, linear
// ramps), the cell-centred mapping, scenes carried along, and the budget.
#include "harness/io/resample.hpp"

#include <gtest/gtest.h>

#include "harness/io/volume_source.hpp"
#include "harness/scenes/generators.hpp"

namespace drc {
namespace {

Volume ramp_x(std::int64_t n, DType t = DType::f32) {
  Volume v({n, 2, 2}, t);
  for (std::int64_t z = 0; z < 2; ++z)
    for (std::int64_t y = 0; y < 2; ++y)
      for (std::int64_t x = 0; x < n; ++x) v.set(v.index(x, y, z), 10.0 * static_cast<double>(x));
  return v;
}

TEST(Resample, SameDimsIsTheIdentityForEveryFilter) {
  const Volume v = generate("cloud", {9, 8, 7}, 2, {}, 1 << 20);
  for (auto f : {ResampleFilter::nearest, ResampleFilter::trilinear, ResampleFilter::box}) {
    const Volume r = resample(v, v.dims(), f);
    ASSERT_EQ(r.dims(), v.dims());
    for (std::size_t i = 0; i < v.voxel_count(); ++i)
      ASSERT_EQ(r.value(i), v.value(i)) << filter_name(f);
  }
}

TEST(Resample, ConstantsStayConstant) {
  Volume v({5, 6, 7}, DType::u16);
  for (std::size_t i = 0; i < v.voxel_count(); ++i) v.set(i, 777);
  for (auto f : {ResampleFilter::nearest, ResampleFilter::trilinear, ResampleFilter::box}) {
    for (const Dims& d : {Dims{2, 3, 4}, Dims{11, 13, 3}, Dims{1, 1, 1}}) {
      const Volume r = resample(v, d, f);
      EXPECT_EQ(r.dtype(), DType::u16);
      for (std::size_t i = 0; i < r.voxel_count(); ++i)
        ASSERT_EQ(r.value(i), 777) << filter_name(f);
    }
  }
}

TEST(Resample, BoxHalvingAveragesPairsNearestPicksOne) {
  const Volume v = ramp_x(8);  // 0, 10, ..., 70
  const Volume box = resample(v, {4, 2, 2}, ResampleFilter::box);
  const Volume nn = resample(v, {4, 2, 2}, ResampleFilter::nearest);
  const Volume tri = resample(v, {4, 2, 2}, ResampleFilter::trilinear);
  for (std::int64_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(box.value(box.index(i, 1, 1)), 20.0 * i + 5);  // mean of voxels 2i, 2i+1
    EXPECT_DOUBLE_EQ(tri.value(tri.index(i, 1, 1)), 20.0 * i + 5);  // u = 2i + 0.5
    EXPECT_DOUBLE_EQ(nn.value(nn.index(i, 1, 1)), 20.0 * i + 10);   // ties go up: voxel 2i + 1
  }
  const Volume third = resample(ramp_x(9), {3, 2, 2}, ResampleFilter::box);
  EXPECT_DOUBLE_EQ(third.value(third.index(2, 0, 0)), 70);  // mean of 60, 70, 80
}

TEST(Resample, TrilinearUpsamplingIsLinearInsideAndClampedAtTheFaces) {
  const Volume v = ramp_x(4);  // centres 0..3, values 0..30
  const Volume r = resample(v, {8, 2, 2}, ResampleFilter::trilinear);
  // Output i sits at u = (i + 0.5) / 2 - 0.5 = i / 2 - 0.25.
  EXPECT_DOUBLE_EQ(r.value(r.index(0, 0, 0)), 0);  // u = -0.25: clamped
  EXPECT_DOUBLE_EQ(r.value(r.index(1, 0, 0)), 2.5);
  EXPECT_DOUBLE_EQ(r.value(r.index(4, 0, 0)), 17.5);
  EXPECT_DOUBLE_EQ(r.value(r.index(7, 0, 0)), 30);  // u = 3.25: clamped
  const Volume u8 = resample(ramp_x(4, DType::u8), {8, 2, 2}, ResampleFilter::trilinear);
  EXPECT_EQ(u8.value(u8.index(1, 0, 0)), 3);  // 2.5 rounds half away from zero
}

TEST(Resample, RefusesBadDimsAndTheBudget) {
  const Volume v = ramp_x(4);
  EXPECT_THROW(resample(v, {0, 2, 2}, ResampleFilter::box), std::invalid_argument);
  EXPECT_THROW(resample(v, {1000, 1000, 1000}, ResampleFilter::box, 1 << 20),
               std::invalid_argument);
  EXPECT_EQ(parse_filter("box"), ResampleFilter::box);
  EXPECT_THROW(parse_filter("cubic"), std::invalid_argument);
}

TEST(Resample, ScenesFollowIsotropicScalesOnly) {
  const Scene s = make_scene("c60", {32, 32, 32}, 1);
  const auto up = resample_scene(s, {32, 32, 32}, {64, 64, 64});
  ASSERT_TRUE(up.has_value());
  EXPECT_DOUBLE_EQ(up->spheres[0].radius, 2 * s.spheres[0].radius);
  EXPECT_DOUBLE_EQ(up->spheres[0].center[0], (s.spheres[0].center[0] + 0.5) * 2 - 0.5);
  EXPECT_FALSE(resample_scene(s, {32, 32, 32}, {64, 32, 32}).has_value());
}

TEST(Resample, ThroughLoadVolumeScalesSpacingAndKeepsTheScene) {
  VolumeSource s;
  s.scene = "c60";
  s.dims = {32, 32, 32};
  s.resample = Dims{16, 16, 16};
  s.filter = ResampleFilter::nearest;
  const LoadedVolume l = load_volume(s);
  EXPECT_EQ(l.volume.dims(), (Dims{16, 16, 16}));
  EXPECT_EQ(l.spacing, (Vec3{2, 2, 2}));
  ASSERT_TRUE(l.scene.has_value());
  EXPECT_EQ(l.notes.back(), "resampled 32x32x32 to 16x16x16 (nearest)");
  s.resample = Dims{16, 16, 8};
  EXPECT_FALSE(load_volume(s).scene.has_value());
  EXPECT_NE(s.describe().find("resampled to 16x16x8 (nearest)"), std::string::npos);
}

}  // namespace
}  // namespace drc
