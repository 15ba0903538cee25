// The peer kernel volpack (kernels/volpack.cpp, built only with libvolpack): its image must be
// the same view of the same volume as drc's kernels, to the tolerance its bilinear resampling
// allows, and it must refuse what VolPack cannot take before VolPack can exit() the process.
#include <gtest/gtest.h>

#ifdef DRC_HAVE_VOLPACK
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
  std::uint64_t union_hits = 0, both = 0, only_a = 0, only_b = 0;
  double depth_median_abs = 0;  // over pixels both hit, voxels
  double disagree_of_union() const {
    return union_hits == 0 ? 0.0
                           : static_cast<double>(only_a + only_b) / static_cast<double>(union_hits);
  }
};

Agreement compare(const ScreenImage& a, const ScreenImage& b) {
  Agreement g;
  std::vector<double> err;
  for (std::size_t i = 0; i < a.hit.size(); ++i) {
    if (a.hit[i] || b.hit[i]) ++g.union_hits;
    if (a.hit[i] && b.hit[i]) {
      ++g.both;
      err.push_back(std::fabs(static_cast<double>(a.depth[i]) - static_cast<double>(b.depth[i])));
    } else if (a.hit[i]) {
      ++g.only_a;
    } else if (b.hit[i]) {
      ++g.only_b;
    }
  }
  if (!err.empty()) {
    std::nth_element(err.begin(), err.begin() + static_cast<std::ptrdiff_t>(err.size() / 2),
                     err.end());
    g.depth_median_abs = err[err.size() / 2];
  }
  return g;
}

// A 3x3x3 block of object voxels lands on the pixels around the ray through its centre voxel: the
// hand-over of the view (object coordinates, viewport, pixel centres, row order, depth) is exact
// to the resampling, in four directions of both signs. (One voxel alone can fall below half
// opacity on every pixel: bilinear resampling spreads it over four.)
TEST(Volpack, VoxelBlockLandsOnItsPixel) {
  const Dims dims{32, 24, 20};
  const IVec3 voxel{11, 7, 13};
  Volume volume(dims, DType::u8);
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx)
        volume.set(volume.index(voxel[0] + dx, voxel[1] + dy, voxel[2] + dz), 200);
    }
  }
  for (const IVec3& d : std::vector<IVec3>{{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}}) {
    const View view(dims, d);
    const Screen screen = make_screen(view);
    const Frame f = render("volpack", volume, view, screen, RenderParams{});
    // The pixel of the voxel centre: (p - o) . e / pitch, rounded.
    double px = 0, py = 0;
    for (int a = 0; a < 3; ++a) {
      px += (static_cast<double>(voxel[a]) - screen.origin[a]) * screen.e1[a] / screen.pitch;
      py += (static_cast<double>(voxel[a]) - screen.origin[a]) * screen.e2[a] / screen.pitch;
    }
    double cx = 0, cy = 0, weight = 0;
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        const std::size_t i = f.screen.at(x, y);
        if (!f.screen.hit[i]) continue;
        cx += x;
        cy += y;
        weight += 1;
      }
    }
    ASSERT_GT(weight, 0) << "dir " << d[0] << "," << d[1] << "," << d[2] << ": no pixel hit";
    EXPECT_NEAR(cx / weight, px, 0.75) << "dir " << d[0] << "," << d[1] << "," << d[2];
    EXPECT_NEAR(cy / weight, py, 0.75) << "dir " << d[0] << "," << d[1] << "," << d[2];
    // Depth: the block's front face (one voxel and a half before its centre along the axis
    // direction) at the continuous depth of fr-lines' convention, within the 8-bit depth code's
    // resolution (2 r / 255 per level at the front, e times that at the back) and one voxel.
    const double expected =
        view.continuous_depth({static_cast<double>(voxel[0]), static_cast<double>(voxel[1]),
                               static_cast<double>(voxel[2])}) -
        1.5;
    const std::size_t centre =
        f.screen.at(static_cast<int>(std::lround(px)), static_cast<int>(std::lround(py)));
    ASSERT_TRUE(f.screen.hit[centre]);
    EXPECT_NEAR(f.screen.depth[centre], expected,
                1.0 + 2.0 * std::exp(1.0) * 2.0 * view.bounding_radius() / 255.0);
  }
}

// Same volume, same view: VolPack's silhouette agrees with fr_ray's and dda's on >= 98 % of the
// screen's pixels and on >= 80 % of the pixels either of them hits (bilinear resampling of binary
// opacity thins the molecule's bonds: about 15 % of that union at 96^3 differs, at the edges), over
// the twelve paper views and the three built-in scenes; depths agree to the 8-bit depth code.
TEST(Volpack, ImageAgreesWithFrRayAndDda) {
  const Dims dims{96, 96, 96};
  for (const std::string scene_name : {"c60", "molecule", "spheres"}) {
    const Volume volume = voxelize(make_scene(scene_name, dims, 1), dims);
    for (const NamedView& nv : preset_views("paper12", 1024)) {
      const View view(dims, nv.direction);
      const Screen screen = make_screen(view);
      const RenderParams params;
      const Frame peer = render("volpack", volume, view, screen, params);
      for (const std::string other : {"fr_ray", "dda"}) {
        const Frame f = render(other, volume, view, screen, params);
        const Agreement g = compare(peer.screen, f.screen);
        const std::string where = fmt::format(
            "{} {} vs volpack, view {}: union {}, both {}, only {} {}, only volpack {}", scene_name,
            other, nv.label, g.union_hits, g.both, other, g.only_b, g.only_a);
        ASSERT_GT(g.union_hits, 100u) << where;
        const double pixels = static_cast<double>(screen.width) * screen.height;
        EXPECT_GE(1.0 - static_cast<double>(g.only_a + g.only_b) / pixels, 0.98) << where;
        EXPECT_LE(g.disagree_of_union(), 0.20) << where;
        // Depth to the resolution of VolPack's 8-bit depth code and one FR step.
        EXPECT_LE(g.depth_median_abs, 3.0) << where;
      }
    }
  }
}

// Thresholds and visit-all are honoured; one thread or two give the same image (one tile).
TEST(Volpack, ThresholdEarlyTerminationAndThreads) {
  const Dims dims{64, 64, 64};
  const Volume volume = voxelize(make_scene("spheres", dims, 3), dims);
  const View view(dims, {3, -5, 7});
  const Screen screen = make_screen(view);
  RenderParams params;
  const Frame one = render("volpack", volume, view, screen, params, 1);
  const Frame two = render("volpack", volume, view, screen, params, 2);
  EXPECT_EQ(one.screen.hit, two.screen.hit);
  EXPECT_EQ(one.screen.depth, two.screen.depth);
  EXPECT_EQ(one.counters, two.counters);
  params.early_termination = false;
  const Frame all = render("volpack", volume, view, screen, params);
  EXPECT_EQ(all.screen.hit, one.screen.hit);  // binary opacity: the first voxel is opaque
  // A threshold above every value: nothing is object, nothing hits.
  params.early_termination = true;
  params.threshold = volume.range().second + 1;
  const Frame none = render("volpack", volume, view, screen, params);
  EXPECT_EQ(none.counters.rays_hit, 0u);
  EXPECT_EQ(one.counters.rays_rectangle, static_cast<std::uint64_t>(screen.width) * screen.height);
}

// A pixel hits where VolPack's opacity is >= 128/255 (about 1/2): shear-warp's bilinear resampling
// leaves rim pixels with less, which cross the object (rays.crossing) but do not hit; every hit
// pixel's value (its opacity) is >= 128/255.
TEST(Volpack, HitsAtHalfOpacity) {
  const Dims dims{48, 48, 48};
  const Volume volume = voxelize(make_scene("spheres", dims, 3), dims);
  for (const IVec3& d : {IVec3{3, -5, 7}, IVec3{1, 1, 1}, IVec3{-7, 2, 3}}) {
    const View view(dims, d);
    const Screen screen = make_screen(view);
    const Frame f = render("volpack", volume, view, screen, RenderParams{});
    ASSERT_GT(f.counters.rays_hit, 100u);
    EXPECT_LT(f.counters.rays_hit, f.counters.rays_crossing) << "no rim pixel below half opacity";
    for (std::size_t i = 0; i < f.screen.hit.size(); ++i) {
      if (f.screen.hit[i]) {
        ASSERT_GE(f.screen.value[i], 128.0f / 255.0f - 1e-6f) << "pixel " << i;
      }
    }
  }
}

// VolPack exits the process on sizes it cannot take: the kernel refuses them first.
TEST(Volpack, RefusesWhatVolPackCannotTake) {
  const KernelInfo& k = find_kernel("volpack");
  for (const Dims& dims : std::vector<Dims>{{1025, 2, 2}, {2, 2, 1025}, {1, 8, 8}, {8, 1, 8}}) {
    const Volume volume(dims, DType::u8);
    const View view(dims, {1, 2, 3});
    try {
      (void)prepare_kernel(k, volume, view, RenderParams{});
      ADD_FAILURE() << "accepted dims " << dims[0] << "x" << dims[1] << "x" << dims[2];
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("[2, 1024]"), std::string::npos) << e.what();
    }
  }
  RenderParams mip;
  mip.projection = Projection::mip;
  const Volume volume(Dims{8, 8, 8}, DType::u8);
  EXPECT_THROW(check_kernel_projection(k, mip), std::invalid_argument);
}

}  // namespace
}  // namespace drc

#else
TEST(Volpack, NotBuilt) {
  GTEST_SKIP() << "libvolpack not found at configure time: no kernel volpack";
}
#endif
