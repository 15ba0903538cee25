// The second peer kernel openvdb (kernels/openvdb.cpp, built only with libopenvdb): the same view
// of the same volume as drc's kernels. Its real per-pixel rays are dda's, so its hit mask and depth
// follow dda_f64 almost pixel for pixel; against the FR kernels (whose rays are the discrete
// lines, warped onto the screen by nearest ray) its hit mask agrees on >= 99 % of the pixels.
#include <gtest/gtest.h>

#ifdef DRC_HAVE_OPENVDB
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/core/views.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "tests/support/render_one.hpp"

namespace drc {
namespace {

using test::render;

struct Agreement {
  std::uint64_t pixels = 0, union_hits = 0, differ = 0;
  double depth_median_abs = 0;  // over pixels both hit, voxels
  double agree_of_screen() const {
    return 1.0 - static_cast<double>(differ) / static_cast<double>(pixels);
  }
};

Agreement compare(const ScreenImage& a, const ScreenImage& b) {
  Agreement g;
  g.pixels = a.hit.size();
  std::vector<double> err;
  for (std::size_t i = 0; i < a.hit.size(); ++i) {
    g.union_hits += a.hit[i] || b.hit[i] ? 1 : 0;
    g.differ += a.hit[i] != b.hit[i] ? 1 : 0;
    if (a.hit[i] && b.hit[i])
      err.push_back(std::fabs(static_cast<double>(a.depth[i]) - static_cast<double>(b.depth[i])));
  }
  if (!err.empty()) {
    std::nth_element(err.begin(), err.begin() + static_cast<std::ptrdiff_t>(err.size() / 2),
                     err.end());
    g.depth_median_abs = err[err.size() / 2];
  }
  return g;
}

std::vector<IVec3> test_directions() {
  std::vector<IVec3> dirs = {{0, 0, 1}, {-1, 0, 0}, {0, 1, 0}, {1, 1, 1}, {3, -5, 7}, {-7, 2, -3}};
  for (const NamedView& nv : preset_views("paper12", 1024)) dirs.push_back(nv.direction);
  return dirs;
}

// Three scenes, eighteen directions (axes of both signs, the diagonal, two generic ones and the
// paper's twelve views): the hit mask agrees with dda_f64's (the same real rays) on >= 99.9 % of
// the screen and depths to rounding (median). Against fr_ray and fr_slice (the nearest FR ray per
// pixel, not the pixel's own ray) the masks differ on thin bonds and rims by up to 2 % of the
// screen for any real-ray kernel (c60 at 64^3: 1.4-2 %); openvdb must differ from them by no more
// than dda_f64 does plus 0.1 % of the screen, and its depths by an FR step and the ray offset.
TEST(Openvdb, HitMaskAgreesWithFrKernelsAndDda) {
  const Dims dims{64, 64, 64};
  for (const std::string scene_name : {"c60", "molecule", "spheres"}) {
    const Volume volume = voxelize(make_scene(scene_name, dims, 1), dims);
    for (const IVec3& d : test_directions()) {
      const View view(dims, d);
      const Screen screen = make_screen(view);
      const RenderParams params;
      const Frame peer = render("openvdb", volume, view, screen, params);
      ASSERT_GT(peer.counters.rays_hit, 100u) << scene_name;
      const Frame dda = render("dda_f64", volume, view, screen, params);
      const Agreement gd = compare(peer.screen, dda.screen);
      EXPECT_GE(gd.agree_of_screen(), 0.999)
          << fmt::format("{} dda_f64 vs openvdb, dir {},{},{}: {} of {} pixels differ", scene_name,
                         d[0], d[1], d[2], gd.differ, gd.pixels);
      EXPECT_LE(gd.depth_median_abs, 1e-3) << scene_name;
      for (const std::string other : {"fr_ray", "fr_slice"}) {
        const Frame f = render(other, volume, view, screen, params);
        const Agreement g = compare(peer.screen, f.screen);
        const Agreement reference = compare(dda.screen, f.screen);
        const std::string where = fmt::format(
            "{} {} vs openvdb, dir {},{},{}: {} of {} pixels differ (dda_f64: {}; union {})",
            scene_name, other, d[0], d[1], d[2], g.differ, g.pixels, reference.differ,
            g.union_hits);
        EXPECT_LE(static_cast<double>(g.differ),
                  static_cast<double>(reference.differ) + 0.001 * static_cast<double>(g.pixels))
            << where;
        EXPECT_GE(g.agree_of_screen(), 0.97) << where;
        EXPECT_LE(g.depth_median_abs, 2.0) << where;
      }
    }
  }
}

// One thread or two give the same image and counters; visit-all finds the same first hits and
// tests more voxels; the threshold is honoured (above every value nothing hits, and the grid is
// empty); uint16 and float volumes with NaN take the same path.
TEST(Openvdb, ThreadsThresholdVisitAllAndDtypes) {
  const Dims dims{48, 40, 36};
  const Volume volume = voxelize(make_scene("spheres", dims, 3), dims);
  const View view(dims, {3, -5, 7});
  const Screen screen = make_screen(view);
  RenderParams params;
  const Frame one = render("openvdb", volume, view, screen, params, 1);
  const Frame two = render("openvdb", volume, view, screen, params, 2);
  EXPECT_EQ(one.screen.hit, two.screen.hit);
  EXPECT_EQ(one.screen.depth, two.screen.depth);
  EXPECT_EQ(one.counters, two.counters);
  EXPECT_EQ(one.counters.rays_rectangle, static_cast<std::uint64_t>(screen.width) * screen.height);
  params.early_termination = false;
  const Frame all = render("openvdb", volume, view, screen, params);
  EXPECT_EQ(all.screen.hit, one.screen.hit);
  EXPECT_EQ(all.screen.depth, one.screen.depth);
  EXPECT_GT(all.counters.voxels_tested, one.counters.voxels_tested);
  params.early_termination = true;
  params.threshold = volume.range().second + 1;
  const Frame none = render("openvdb", volume, view, screen, params);
  EXPECT_EQ(none.counters.rays_hit, 0u);
  EXPECT_EQ(none.counters.rays_crossing, one.counters.rays_crossing);

  // The same occupancy in uint16 and float32 (with NaN voxels, never objects) gives the same mask.
  Volume u16(dims, DType::u16), f32(dims, DType::f32);
  for (std::size_t i = 0; i < volume.voxel_count(); ++i) {
    const double v = volume.value(i);
    u16.set(i, v * 100);
    f32.set(i, v > 0 ? v / 255.0 : std::nan(""));
  }
  RenderParams p16, pf;
  p16.threshold = 100;
  pf.threshold = 0.5 / 255.0;
  EXPECT_EQ(render("openvdb", u16, view, screen, p16).screen.hit, one.screen.hit);
  EXPECT_EQ(render("openvdb", f32, view, screen, pf).screen.hit, one.screen.hit);
}

// Only first_hit; a voxel block lands on its pixel with the depth of its front face.
TEST(Openvdb, ProjectionAndOneBlock) {
  RenderParams mip;
  mip.projection = Projection::mip;
  EXPECT_THROW(check_kernel_projection(find_kernel("openvdb"), mip), std::invalid_argument);
  const Dims dims{32, 24, 20};
  Volume volume(dims, DType::u8);
  volume.set(volume.index(11, 7, 13), 200);
  const View view(dims, {0, 0, 1});
  const Screen screen = make_screen(view);
  const Frame f = render("openvdb", volume, view, screen, RenderParams{});
  ASSERT_GE(f.counters.rays_hit, 1u);
  const double expected = view.continuous_depth({11, 7, 13}) - 0.5;
  for (std::size_t i = 0; i < f.screen.hit.size(); ++i) {
    if (f.screen.hit[i]) {
      EXPECT_NEAR(f.screen.depth[i], expected, 1e-6);
    }
  }
}

}  // namespace
}  // namespace drc

#else
TEST(Openvdb, NotBuilt) {
  GTEST_SKIP() << "libopenvdb not found at configure time: no kernel openvdb";
}
#endif
