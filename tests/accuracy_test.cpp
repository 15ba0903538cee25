// Issue "what accuracy costs": kernels against the analytic truth.
//
// The bound the discretization implies for FR depth (nearest warp): a pixel's real ray and its
// nearest FR ray are at most half a ray spacing apart across each screen axis (<= sqrt(2)/2 voxel
// laterally), and along the FR ray the first voxel centre inside the object lies less than one
// step behind the surface, one step moving the depth by (w + a1 + a2)/|d| <= sqrt(3). So where the
// true surface faces the viewer within 60 degrees, |depth error| <= sqrt(3) + (sqrt(2)/2) tan 60
// ~= 2.96 voxels. Silhouette pixels (both hit, but different parts) are outside the bound.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/ground_truth.hpp"
#include "harness/verify/metrics.hpp"

namespace drc {
namespace {

constexpr double kFrDepthBound = 2.96;

Scene one_sphere(const Dims& dims) {
  Scene s;
  const double n = static_cast<double>(dims[0]);
  s.spheres.push_back({{0.49 * n, 0.52 * n, 0.47 * n}, 0.31 * n, 200});
  return s;
}

TEST(Accuracy, FrDepthWithinDiscretizationBoundAndFallsWithResolution) {
  double previous_rel = 1e9;
  for (std::int64_t n : {32, 64, 128}) {
    const Dims dims{n, n, n};
    const Scene scene = one_sphere(dims);
    const Volume volume = voxelize(scene, dims);
    for (const IVec3& d : {IVec3{3, 5, 7}, IVec3{-9, 2, 1}, IVec3{1, -1, -1}}) {
      const View view(dims, d);
      const Screen screen = make_screen(view);
      RenderParams params;
      const Frame f = render_frame(find_kernel("fr_ray"), {volume, view, screen, params}, {});
      const ScreenImage truth = ground_truth(scene, view, screen, 1.0);
      int checked = 0;
      for (std::size_t i = 0; i < truth.hit.size(); ++i) {
        if (!truth.hit[i] || !f.screen.hit[i]) continue;
        double facing = 0;
        for (int a = 0; a < 3; ++a) facing -= truth.normal[3 * i + a] * screen.u[a];
        if (facing < 0.5) continue;  // more than 60 degrees from the view
        ++checked;
        ASSERT_LE(std::fabs(f.screen.depth[i] - truth.depth[i]), kFrDepthBound)
            << "dims " << n << " dir (" << d[0] << "," << d[1] << "," << d[2] << ") pixel " << i;
      }
      EXPECT_GT(checked, 100);
    }
    const View view(dims, {3, 5, 7});
    const Screen screen = make_screen(view);
    const Frame f = render_frame(find_kernel("fr_ray"), {volume, view, screen, RenderParams{}}, {});
    const AccuracyMetrics m = compare_to_truth(f.screen, ground_truth(scene, view, screen, 1.0));
    const double rel = m.depth_rmse / static_cast<double>(n);  // in units of the scene's size
    EXPECT_LT(rel, previous_rel) << "FR relative depth RMSE must fall with resolution, N = " << n;
    EXPECT_LT(m.depth_median_abs, 1.0) << n;
    previous_rel = rel;
  }
}

// The truth honours the threshold (a primitive is object iff its value >= threshold): at a
// threshold that excludes some of the spheres scene's 24 spheres (values 60-254), fr_ray and
// dda_f64 are as close to the truth as at threshold 1 (silhouette under 1 %, median depth error
// under an FR step), while the truth of every primitive is visibly wrong for them (it shows the
// spheres the volume left out).
TEST(Accuracy, TruthHonoursTheThreshold) {
  const Dims dims{96, 96, 96};
  const Scene scene = make_scene("spheres", dims, 1);
  const Volume volume = voxelize(scene, dims);
  const double threshold = 200;
  const Scene kept = object_primitives(scene, threshold);
  ASSERT_GT(kept.spheres.size(), 0u);
  ASSERT_LT(kept.spheres.size(), scene.spheres.size());
  for (const IVec3& d : {IVec3{3, 5, 7}, IVec3{-9, 2, 1}, IVec3{0, 0, 1}}) {
    const View view(dims, d);
    const Screen screen = make_screen(view);
    RenderParams params;
    params.threshold = threshold;
    const ScreenImage truth = ground_truth(scene, view, screen, threshold);
    const ScreenImage every = ground_truth(scene, view, screen, 1.0);
    for (const char* kernel : {"fr_ray", "dda_f64"}) {
      const Frame f = render_frame(find_kernel(kernel), {volume, view, screen, params}, {});
      const AccuracyMetrics m = compare_to_truth(f.screen, truth);
      EXPECT_LT(m.silhouette_pct, 1.0) << kernel << " dir " << d[0] << "," << d[1] << "," << d[2];
      EXPECT_LT(m.depth_median_abs, 1.0) << kernel;
      EXPECT_GT(compare_to_truth(f.screen, every).silhouette_pct, 2.0 * m.silhouette_pct + 1.0)
          << kernel << ": the spheres below the threshold must show in the unfiltered truth";
    }
  }
  // Above every value nothing is object; at or below the lowest value, everything.
  const View view(dims, {1, 2, 3});
  const Screen screen = make_screen(view, 32);
  const ScreenImage none = ground_truth(scene, view, screen, 255.5);
  EXPECT_EQ(std::count(none.hit.begin(), none.hit.end(), 1), 0);
  EXPECT_EQ(object_primitives(scene, 60).spheres.size(), scene.spheres.size());
}

// The scene parameter value=V: a binary scene (every primitive V, outside 0), its analytic form
// with the same values, so the fair iso-value of an interpolating kernel is V / 2.
TEST(Accuracy, BinarySceneParameter) {
  VolumeSource src;
  src.scene = "c60";
  src.dims = {32, 32, 32};
  src.params["value"] = "220";
  const LoadedVolume loaded = load_volume(src);
  ASSERT_TRUE(loaded.scene.has_value());
  for (const Sphere& sp : loaded.scene->spheres) EXPECT_EQ(sp.value, 220);
  for (const Cylinder& c : loaded.scene->cylinders) EXPECT_EQ(c.value, 220);
  std::uint64_t inside = 0;
  for (std::size_t i = 0; i < loaded.volume.voxel_count(); ++i) {
    const double v = loaded.volume.value(i);
    ASSERT_TRUE(v == 0 || v == 220) << v;
    inside += v > 0 ? 1 : 0;
  }
  EXPECT_GT(inside, 100u);
  src.params["value"] = "300";
  EXPECT_THROW(load_volume(src), std::invalid_argument);
}

// The FR half-step bias (README, Depth): at the hit voxel's centre fr_ray's depth is biased by
// about |d| / (2w); taken at the FR ray's entry into the hit voxel (fr_depth = entry) the bias is
// mostly gone. Along an axis the entry is exactly half a voxel in front of the centre (checked
// exactly below). The statistical part takes oblique directions only: along an axis the FR rays
// are the grid's columns and the centre's error is ceil(z) - z of the surface depth z, which over
// one sphere's nearly flat cap is not spread evenly over [0, 1) (measured: median +0.19 at this
// sphere, where the oblique directions give 0.40-0.87, each within 0.25 of |d| / (2w)).
TEST(Accuracy, FrEntryDepthRemovesTheHalfStepBias) {
  const Dims dims{96, 96, 96};
  const Scene scene = one_sphere(dims);
  const Volume volume = voxelize(scene, dims);
  {
    const View axis(dims, {0, 0, 1});
    for (std::int64_t x : {0, 17, 95})
      EXPECT_NEAR(
          fr_entry_depth(axis, 3, -5, x),
          axis.continuous_depth({static_cast<double>(-3 + 0), 5.0, static_cast<double>(x)}) - 0.5,
          1e-9);
  }
  for (const IVec3& d : {IVec3{3, 5, 7}, IVec3{1, 1, 1}, IVec3{-9, 2, 1}}) {
    const View view(dims, d);
    const Screen screen = make_screen(view);
    const ScreenImage truth = ground_truth(scene, view, screen, 1.0);
    const KernelInput in{volume, view, screen, RenderParams{}};
    ImageEffects centre, entry;
    entry.fr_depth = FrDepth::entry;
    const Frame fc = render_frame(find_kernel("fr_ray"), in, {}, nullptr, centre);
    const Frame fe = render_frame(find_kernel("fr_ray"), in, {}, nullptr, entry);
    EXPECT_EQ(fc.screen.hit, fe.screen.hit);
    const AccuracyMetrics mc = compare_to_truth(fc.screen, truth);
    const AccuracyMetrics me = compare_to_truth(fe.screen, truth);
    double len = 0;
    for (auto c : d) len += static_cast<double>(c * c);
    const double w =
        static_cast<double>(std::max({std::llabs(d[0]), std::llabs(d[1]), std::llabs(d[2])}));
    const double half_step = std::sqrt(len) / (2 * w);
    const std::string where = fmt::format("dir {},{},{}", d[0], d[1], d[2]);
    EXPECT_NEAR(mc.depth_bias, half_step, 0.25) << where;
    EXPECT_LT(std::fabs(me.depth_bias), 0.5 * std::fabs(mc.depth_bias)) << where;
    EXPECT_LT(me.depth_median_abs, mc.depth_median_abs) << where;
  }
}

// A smooth field (signed distance of a sphere, iso 0): trilinear interpolation is nearly exact,
// so raymarch's error is the step's. Without refinement it must fall as h shrinks (monotone within
// 0.02 voxel); with refinement it must be at least as good as without, at every h.
TEST(Accuracy, RaymarchErrorFallsAsStepShrinks) {
  const Dims dims{40, 44, 36};
  const Vec3 c{19.3, 22.1, 17.6};
  const double radius = 13.0;
  auto sdf = [&](const Vec3& p) {
    double d = 0;
    for (int a = 0; a < 3; ++a) d += (p[a] - c[a]) * (p[a] - c[a]);
    return radius - std::sqrt(d);
  };
  Volume volume(dims, DType::f32);
  for (std::int64_t z = 0; z < dims[2]; ++z)
    for (std::int64_t y = 0; y < dims[1]; ++y)
      for (std::int64_t x = 0; x < dims[0]; ++x)
        volume.set(volume.index(x, y, z), sdf({double(x), double(y), double(z)}));
  const View view(dims, {-4, 7, 3});
  const Screen screen = make_screen(view, 48);
  const ScreenImage truth = ground_truth_field(sdf, 0.0, view, screen, 0.01);
  double previous = 1e9;
  for (double h : {2.0, 1.0, 0.5, 0.25, 0.1}) {
    RenderParams params;
    params.threshold = 0.0;
    params.step = h;
    params.refine = false;
    const Frame plain = render_frame(find_kernel("raymarch"), {volume, view, screen, params}, {});
    params.refine = true;
    const Frame refined = render_frame(find_kernel("raymarch"), {volume, view, screen, params}, {});
    const double e_plain = compare_to_truth(plain.screen, truth).depth_rmse;
    const double e_refined = compare_to_truth(refined.screen, truth).depth_rmse;
    EXPECT_LE(e_plain, previous + 0.02) << "h = " << h;
    EXPECT_LE(e_refined, e_plain + 1e-9) << "h = " << h;
    EXPECT_LT(e_refined, 0.05) << "h = " << h;
    previous = e_plain;
  }
  EXPECT_LT(previous, 0.1);  // h = 0.1 without refinement
}

}  // namespace
}  // namespace drc
