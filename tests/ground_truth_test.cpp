// The analytic truth agrees with brute-force double-precision sampling of the same rays.
#include "harness/verify/ground_truth.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "harness/scenes/generators.hpp"
#include "harness/verify/metrics.hpp"

namespace drc {
namespace {

bool inside_scene(const Scene& s, const Vec3& p) {
  for (const Sphere& sp : s.spheres) {
    double d = 0;
    for (int a = 0; a < 3; ++a) d += (p[a] - sp.center[a]) * (p[a] - sp.center[a]);
    if (d <= sp.radius * sp.radius) return true;
  }
  for (const Cylinder& c : s.cylinders) {
    Vec3 ax{}, ap{};
    double len2 = 0, t = 0;
    for (int a = 0; a < 3; ++a) {
      ax[a] = c.b[a] - c.a[a];
      ap[a] = p[a] - c.a[a];
      len2 += ax[a] * ax[a];
      t += ap[a] * ax[a];
    }
    t /= len2;
    if (t < 0 || t > 1) continue;
    double r2 = 0;
    for (int a = 0; a < 3; ++a) r2 += (ap[a] - t * ax[a]) * (ap[a] - t * ax[a]);
    if (r2 <= c.radius * c.radius) return true;
  }
  return false;
}

TEST(GroundTruth, MatchesBruteForceSampling) {
  for (const char* name : {"c60", "molecule", "spheres"}) {
    const Dims dims{40, 36, 44};
    const Scene scene = make_scene(name, dims, 5);
    const View view(dims, {3, -5, 7});
    const Screen screen = make_screen(view, 24);
    const ScreenImage truth = ground_truth(scene, view, screen, 1.0);
    // Coarse march for the first inside sample, then bisection: independent of the closed forms.
    const double step = 1e-2;
    int hits = 0;
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        const Vec3 o = screen.pixel_center(x, y);
        auto inside_at = [&](double t) {
          return inside_scene(
              scene, {o[0] + t * screen.u[0], o[1] + t * screen.u[1], o[2] + t * screen.u[2]});
        };
        double t_hit = -1;
        for (double t = 0; t < 2 * view.bounding_radius(); t += step) {
          if (inside_at(t)) {
            double a = t - step, b = t;
            for (int k = 0; k < 40; ++k) (inside_at(0.5 * (a + b)) ? b : a) = 0.5 * (a + b);
            t_hit = b;
            break;
          }
        }
        const std::size_t i = truth.at(x, y);
        // A ray grazing a primitive within the sampling step may be missed by the sampler.
        if ((t_hit >= 0) != (truth.hit[i] != 0)) {
          ADD_FAILURE() << name << " pixel (" << x << "," << y << ") truth hit "
                        << int(truth.hit[i]) << " sampled " << t_hit;
          continue;
        }
        if (t_hit < 0) continue;
        ++hits;
        EXPECT_NEAR(truth.depth[i], t_hit, 1e-4) << name << " pixel " << x << "," << y;
      }
    }
    EXPECT_GT(hits, 10) << name;
  }
}

TEST(GroundTruth, MarschnerLobbFieldCrossesIso) {
  const Dims dims{41, 41, 41};
  auto f = [&](const Vec3& p) {
    const Vec3 q = marschner_lobb_coords(dims, p);
    return marschner_lobb(q[0], q[1], q[2]);
  };
  const View view(dims, {-2, 3, -9});
  const Screen screen = make_screen(view, 20);
  const ScreenImage truth = ground_truth_field(f, 0.5, view, screen, 0.05);
  // Every hit is on or inside the iso-surface; those not on a box face are on it to 1e-6.
  int crossings = 0;
  for (std::size_t i = 0; i < truth.hit.size(); ++i) {
    if (!truth.hit[i]) continue;
    EXPECT_GE(truth.value[i], 0.5 - 1e-6);
    crossings += std::fabs(truth.value[i] - 0.5) < 1e-6 ? 1 : 0;
  }
  EXPECT_GT(crossings, 50);
}

TEST(Metrics, IdenticalAndShifted) {
  ScreenImage a;
  a.reset(4, 1);
  a.hit = {1, 1, 0, 1};
  a.depth = {1, 2, -1, 4};
  a.shade = {0.5f, 0.5f, 0, 1};
  for (int i = 0; i < 4; ++i) a.normal[3 * i + 2] = -1;
  AccuracyMetrics m = compare_to_truth(a, a);
  EXPECT_EQ(m.silhouette_pct, 0);
  EXPECT_EQ(m.depth_rmse, 0);
  EXPECT_EQ(m.psnr_db, 999);
  ScreenImage b = a;
  b.hit[3] = 0;
  b.depth[0] += 1;
  m = compare_to_truth(b, a);
  EXPECT_DOUBLE_EQ(m.silhouette_pct, 25.0);
  EXPECT_DOUBLE_EQ(m.depth_rmse, std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(m.depth_max_abs, 1.0);
  EXPECT_NEAR(m.psnr_db, 10 * std::log10(4.0), 1e-9);
}

// p95 and the rim count: a pixel both hit 40 voxels off (a front sphere's rim over a back one) is
// counted apart, and the RMSE without it is the other pixels'.
TEST(Metrics, P95AndRimPixelsApart) {
  ScreenImage truth;
  truth.reset(20, 1);
  for (int i = 0; i < 20; ++i) {
    truth.hit[i] = 1;
    truth.depth[i] = 10;
    truth.normal[3 * i + 2] = -1;
  }
  ScreenImage img = truth;
  for (int i = 0; i < 20; ++i) img.depth[i] = 10.0f + 0.1f * static_cast<float>(i);  // 0 .. 1.9
  img.depth[7] = 50;                                                                 // a rim
  const AccuracyMetrics m = compare_to_truth(img, truth);
  EXPECT_EQ(m.rim_pixels, 1u);
  EXPECT_DOUBLE_EQ(m.rim_pct, 5.0);
  EXPECT_NEAR(m.depth_p95_abs, 40.0, 1e-4);  // the 19th of 20 sorted errors is the rim
  EXPECT_NEAR(m.depth_median_abs, 1.1, 1e-4);
  double sq = 0;
  for (int i = 0; i < 20; ++i) sq += i == 7 ? 0 : 0.01 * i * i;
  EXPECT_NEAR(m.depth_rmse_no_rim, std::sqrt(sq / 19), 1e-5);
  EXPECT_GT(m.depth_rmse, 8.0);
}

}  // namespace
}  // namespace drc
