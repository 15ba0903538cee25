// Voxel spacing (issue 18): the grid keeps its exact FR rays, the screen, depth and normals are in
// world units. An ellipsoid of the grid that is a sphere of the world must render as a disc of the
// sphere's radius from every direction, for the FR kernels and the DDA; ignoring the spacing must
// not (the test can fail); unit spacing changes nothing.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "harness/core/views.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/pixel_verify.hpp"

namespace drc {
namespace {

constexpr double kRadius = 18.0;  // world units

// A grid of dims n whose voxels of world distance <= kRadius from the world centre are 200.
Volume world_sphere(const Dims& n, const Vec3& spacing) {
  Volume v(n, DType::u8);
  auto* data = static_cast<std::uint8_t*>(v.raw_bytes());
  std::size_t i = 0;
  for (std::int64_t z = 0; z < n[2]; ++z) {
    for (std::int64_t y = 0; y < n[1]; ++y) {
      for (std::int64_t x = 0; x < n[0]; ++x, ++i) {
        const IVec3 p{x, y, z};
        double r2 = 0;
        for (int a = 0; a < 3; ++a) {
          const double d =
              (static_cast<double>(p[a]) - 0.5 * static_cast<double>(n[a] - 1)) * spacing[a];
          r2 += d * d;
        }
        data[i] = r2 <= kRadius * kRadius ? 200 : 0;
      }
    }
  }
  return v;
}

struct DiscCheck {
  int inner_misses = 0, outer_hits = 0, hits = 0;
  double area_ratio = 0;  // hit area / (pi R^2)
  double centre_depth_error = 0;
};

// Pixels farther than `tolerance` inside the disc must hit, farther outside must miss.
DiscCheck check_disc(const View& view, const Screen& screen, const ScreenImage& image,
                     double tolerance) {
  DiscCheck c;
  const Vec3 centre = view.to_world(view.volume_center());
  const Vec3 u = view.world_direction();
  double best = 1e300;
  for (int y = 0; y < screen.height; ++y) {
    for (int x = 0; x < screen.width; ++x) {
      const Vec3 p = screen.world_center(x, y);
      Vec3 q{p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
      const double along = q[0] * u[0] + q[1] * u[1] + q[2] * u[2];
      for (int a = 0; a < 3; ++a) q[a] -= along * u[a];
      const double dist = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      const bool hit = image.hit[image.at(x, y)] != 0;
      c.hits += hit ? 1 : 0;
      if (dist < kRadius - tolerance && !hit) ++c.inner_misses;
      if (dist > kRadius + tolerance && hit) ++c.outer_hits;
      if (hit && dist < best) {
        best = dist;
        // At the disc's centre the sphere's front is kRadius before the centre's depth.
        c.centre_depth_error = image.depth[image.at(x, y)] - (view.bounding_radius() - kRadius);
      }
    }
  }
  c.area_ratio = c.hits * screen.pitch * screen.pitch / (3.14159265358979 * kRadius * kRadius);
  return c;
}

std::vector<Vec3> world_directions() {
  std::vector<Vec3> dirs = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, -1, 1}, {-1, 2, 3}};
  for (const NamedView& v : paper12_views()) {
    dirs.push_back({static_cast<double>(v.direction[0]), static_cast<double>(v.direction[1]),
                    static_cast<double>(v.direction[2])});
  }
  return dirs;
}

TEST(Spacing, WorldSphereRendersAsADiscFromEveryDirection) {
  const Vec3 spacing{1.0, 1.5, 3.0};
  const Dims dims{44, 30, 16};  // 44 x 45 x 48 world units
  const Volume volume = world_sphere(dims, spacing);
  RenderParams params;
  params.threshold = 100;
  // The silhouette of a voxelized sphere is off by up to half a voxel's diagonal; the warp adds
  // up to a ray spacing (fr) or nothing (dda).
  const double tolerance = 0.5 * std::sqrt(1 + 1.5 * 1.5 + 9.0) + 2.25;
  for (const char* name : {"fr_ray", "fr_slice", "full_scan", "dda", "dda_f64"}) {
    const KernelInfo& kernel = find_kernel(name);
    for (const Vec3& w : world_directions()) {
      const IVec3 d = grid_direction(w, spacing, kDefaultPrecision);
      const View view(dims, d, spacing);
      const Screen screen = make_screen(view, 96);
      const KernelInput in{volume, view, screen, params};
      const Frame frame = render_frame(kernel, in, {});
      const DiscCheck c = check_disc(view, screen, frame.screen, tolerance);
      const std::string where = fmt::format("kernel {} world dir ({},{},{}) grid dir ({},{},{})",
                                            name, w[0], w[1], w[2], d[0], d[1], d[2]);
      EXPECT_EQ(c.inner_misses, 0) << where;
      EXPECT_EQ(c.outer_hits, 0) << where;
      EXPECT_NEAR(c.area_ratio, 1.05, 0.15) << where;
      EXPECT_LT(std::fabs(c.centre_depth_error), 3.5) << where << " depth error";
      // The world direction rendered is the requested one up to the quantization.
      const Vec3 u = view.world_direction();
      const double len = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      EXPECT_GT((u[0] * w[0] + u[1] * w[1] + u[2] * w[2]) / len, 1 - 1e-5) << where;
      if (kernel.space == IndexSpace::pixels) {
        EXPECT_TRUE(verify_pixels(kernel, in, frame.screen).ok()) << where;
      }
    }
  }
}

TEST(Spacing, IgnoringTheSpacingIsNotADisc) {
  const Vec3 spacing{1.0, 1.5, 3.0};
  const Dims dims{44, 30, 16};
  const Volume volume = world_sphere(dims, spacing);
  RenderParams params;
  params.threshold = 100;
  const View view(dims, {1, 0, 0});  // looking along x: the y-z ellipse shows
  const Screen screen = make_screen(view, 96);
  const Frame frame = render_frame(find_kernel("fr_ray"), {volume, view, screen, params}, {});
  const DiscCheck c = check_disc(view, screen, frame.screen, 2.0);
  EXPECT_GT(c.inner_misses + c.outer_hits, 100);
}

TEST(Spacing, UnitSpacingIsTheGrid) {
  const View a({20, 30, 40}, {3, -5, 7});
  const View b({20, 30, 40}, {3, -5, 7}, {1, 1, 1});
  EXPECT_EQ(a.world_direction(), a.unit_direction());
  EXPECT_EQ(a.depth_scale(), 1.0);
  const Screen sa = make_screen(a, 0), sb = make_screen(b, 0);
  EXPECT_EQ(sa.width, 54);  // ceil(diagonal of 20x30x40)
  EXPECT_EQ(sa.origin, sb.origin);
  EXPECT_EQ(sa.pixel_center(3, 4), sa.world_center(3, 4));
}

TEST(Spacing, WorldDirectionsMapThroughTheSpacing) {
  const Vec3 spacing{1, 1, 3};
  // World (1,0,1) is grid (1,0,1/3).
  EXPECT_EQ(grid_direction(Vec3{1, 0, 1}, spacing, 1024), (IVec3{1024, 0, 341}));
  // Integer world directions on an isotropic grid stay exact.
  EXPECT_EQ(grid_direction(IVec3{3, 5, 7}, {2, 2, 2}, 1024), (IVec3{3, 5, 7}));
  const View view({10, 10, 10}, {1024, 0, 341}, spacing);
  EXPECT_NEAR(view.world_direction()[0], std::sqrt(0.5), 1e-3);
  EXPECT_NEAR(view.world_direction()[2], std::sqrt(0.5), 1e-3);
  EXPECT_NEAR(view.bounding_radius(), 0.5 * std::sqrt(100 + 100 + 900.0), 1e-12);
  EXPECT_THROW(View({4, 4, 4}, {1, 0, 0}, {1, 0, 1}), std::invalid_argument);
  EXPECT_THROW(parse_spacing("1,2"), std::invalid_argument);
  EXPECT_THROW(parse_spacing("1,-2,3"), std::invalid_argument);
  EXPECT_THROW(parse_spacing("nan"), std::invalid_argument);
  EXPECT_EQ(parse_spacing("2.5"), (Vec3{2.5, 2.5, 2.5}));
}

}  // namespace
}  // namespace drc
