// Issue "what accuracy costs": kernels against the analytic truth.
//
// The bound the discretization implies for FR depth (nearest warp): a pixel's real ray and its
// nearest FR ray are at most half a ray spacing apart across each screen axis (<= sqrt(2)/2 voxel
// laterally), and along the FR ray the first voxel centre inside the object lies less than one
// step behind the surface, one step moving the depth by (w + a1 + a2)/|d| <= sqrt(3). So where the
// true surface faces the viewer within 60 degrees, |depth error| <= sqrt(3) + (sqrt(2)/2) tan 60
// ~= 2.96 voxels. Silhouette pixels (both hit, but different parts) are outside the bound.
#include <gtest/gtest.h>

#include <cmath>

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
      const ScreenImage truth = ground_truth(scene, view, screen);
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
    const AccuracyMetrics m = compare_to_truth(f.screen, ground_truth(scene, view, screen));
    const double rel = m.depth_rmse / static_cast<double>(n);  // in units of the scene's size
    EXPECT_LT(rel, previous_rel) << "FR relative depth RMSE must fall with resolution, N = " << n;
    EXPECT_LT(m.depth_median_abs, 1.0) << n;
    previous_rel = rel;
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
