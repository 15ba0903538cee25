// raymarch: the iso-surface of a smooth field against analytic geometry (a signed-distance sphere,
// linear fields, which trilinear interpolation reproduces exactly), rays that start inside an
// object, what bisection buys, and the visit count (one per field evaluation).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "harness/render/render.hpp"
#include "harness/verify/pixel_verify.hpp"
#include "harness/verify/verify.hpp"

namespace drc {
namespace {

double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

// A float volume holding f at every voxel centre.
template <class F>
Volume sampled(const Dims& dims, F&& f) {
  Volume v(dims, DType::f32);
  float* data = v.data<float>();
  for (std::int64_t z = 0; z < dims[2]; ++z) {
    for (std::int64_t y = 0; y < dims[1]; ++y) {
      for (std::int64_t x = 0; x < dims[0]; ++x) {
        data[v.index(x, y, z)] = static_cast<float>(
            f(Vec3{static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)}));
      }
    }
  }
  return v;
}

struct SphereField {
  Vec3 c;
  double r;
  double operator()(const Vec3& p) const {
    const Vec3 d = sub(p, c);
    return r - std::sqrt(dot(d, d));
  }
  // First t >= 0 of o + t u on the sphere; `miss` is the distance from c to the line.
  std::optional<double> entry(const Vec3& o, const Vec3& u, double& miss) const {
    const Vec3 oc = sub(o, c);
    const double b = dot(oc, u);
    const double d2 = std::max(0.0, dot(oc, oc) - b * b);
    miss = std::sqrt(d2);
    if (d2 > r * r) return std::nullopt;
    return -b - std::sqrt(r * r - d2);
  }
};

struct SphereErrors {
  double worst_depth = 0, worst_normal_cos = 1;
  std::size_t compared = 0;
};

SphereErrors sphere_errors(const Volume& volume, const SphereField& sphere, const IVec3& d,
                           const RenderParams& params, double max_depth_error) {
  const KernelInfo& kernel = find_kernel("raymarch");
  const View view(volume.dims(), d);
  const Screen screen = make_screen(view);
  const KernelInput in{volume, view, screen, params};
  const Frame frame = render_frame(kernel, in, {});
  const std::string where = fmt::format("raymarch dir ({},{},{}) h {} refine {}", d[0], d[1], d[2],
                                        params.step, params.refine);
  const PixelReport report = verify_pixels(kernel, in, frame.screen);
  EXPECT_TRUE(report.ok()) << report.first_bad;
  const Vec3 u = view.unit_direction();
  SphereErrors e;
  for (int y = 0; y < screen.height; ++y) {
    for (int x = 0; x < screen.width; ++x) {
      const Vec3 o = screen.pixel_center(x, y);
      double miss = 0;
      const std::optional<double> t = sphere.entry(o, u, miss);
      const std::size_t i = frame.screen.at(x, y);
      const bool hit = frame.screen.hit[i] != 0;
      if (miss > sphere.r + 1.0) {
        EXPECT_FALSE(hit) << where << " pixel " << x << "," << y;
      }
      if (!t || miss > 0.8 * sphere.r) continue;
      EXPECT_TRUE(hit) << where << " pixel " << x << "," << y;
      if (!hit) continue;
      const double err = std::fabs(frame.screen.depth[i] - *t);
      EXPECT_LE(err, max_depth_error) << where << " pixel " << x << "," << y;
      e.worst_depth = std::max(e.worst_depth, err);
      Vec3 p{}, n{};
      for (int a = 0; a < 3; ++a) p[a] = o[a] + *t * u[a];
      const Vec3 out = sub(p, sphere.c);
      for (int a = 0; a < 3; ++a) n[a] = frame.screen.normal[3 * i + a];
      e.worst_normal_cos = std::min(e.worst_normal_cos, dot(n, out) / sphere.r);
      ++e.compared;
    }
  }
  return e;
}

TEST(Raymarch, SignedDistanceSphereWithinTwentiethOfAVoxel) {
  const Dims dims{48, 48, 48};
  const SphereField sphere{{23.3, 24.1, 22.7}, 16.0};
  const Volume volume = sampled(dims, sphere);
  RenderParams params;
  params.threshold = 0.0;
  params.step = 0.1;
  params.refine = true;
  for (const IVec3& d : {IVec3{3, 5, -7}, IVec3{1, 1, 1}, IVec3{-2, 1, 0}, IVec3{0, 0, 1}}) {
    const SphereErrors e = sphere_errors(volume, sphere, d, params, 0.05);
    EXPECT_GT(e.compared, 450u);  // pi (0.8 r)^2 pixels of pitch ~1
    // Normals from the gradient of the interpolated field: within a few degrees of the sphere's.
    EXPECT_GT(e.worst_normal_cos, std::cos(3.0 * std::numbers::pi / 180.0))
        << "dir " << d[0] << d[1] << d[2];
  }
}

TEST(Raymarch, BisectionIsWhatMakesItAccurate) {
  const Dims dims{48, 48, 48};
  const SphereField sphere{{23.3, 24.1, 22.7}, 16.0};
  const Volume volume = sampled(dims, sphere);
  RenderParams params;
  params.threshold = 0.0;
  params.step = 0.5;
  params.refine = false;
  // Without refinement the depth is the first sample past the surface: off by up to h.
  const SphereErrors coarse = sphere_errors(volume, sphere, {3, 5, -7}, params, 0.5 + 0.05);
  EXPECT_GT(coarse.worst_depth, 0.3);
  params.refine = true;  // the same step with bisection
  const SphereErrors refined = sphere_errors(volume, sphere, {3, 5, -7}, params, 0.05);
  EXPECT_LT(refined.worst_depth, 0.05);
}

TEST(Raymarch, LinearFieldsAreExact) {
  // Trilinear interpolation reproduces a linear field; with a . u > 0 componentwise the clamped
  // field grows monotonically along the ray, so the crossing is unique and known in closed form.
  const Dims dims{20, 17, 23};
  struct Case {
    Vec3 a;
    double b;
    IVec3 dir;
  };
  for (const Case& c :
       {Case{{0.7, -0.3, 0.5}, -3.0, {2, -1, 3}}, Case{{0.2, 0.3, 0.4}, -3.0, {1, 1, 1}},
        Case{{-0.6, 0.1, 0.05}, 12.0, {-4, 1, 1}}}) {
    const double b = c.b, iso = 2.0;
    const Volume volume = sampled(dims, [&](const Vec3& p) { return dot(c.a, p) + b; });
    RenderParams params;
    params.threshold = iso;
    params.step = 0.7;
    const View view(dims, c.dir);
    const Screen screen = make_screen(view);
    const KernelInput in{volume, view, screen, params};
    const KernelInfo& kernel = find_kernel("raymarch");
    const Frame frame = render_frame(kernel, in, {});
    ASSERT_TRUE(verify_pixels(kernel, in, frame.screen).ok());
    const Vec3 u = view.unit_direction();
    const double au = dot(c.a, u);
    const double alen = std::sqrt(dot(c.a, c.a));
    std::size_t compared = 0;
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        const Vec3 o = screen.pixel_center(x, y);
        const double t = (iso - b - dot(c.a, o)) / au;
        bool interior = true;
        for (int k = 0; k < 3; ++k) {
          const double p = o[k] + t * u[k];
          interior = interior && p > 0.0 && p < static_cast<double>(dims[k] - 1);
        }
        const std::size_t i = frame.screen.at(x, y);
        if (!interior) continue;
        ASSERT_TRUE(frame.screen.hit[i]) << "pixel " << x << "," << y;
        ++compared;
        EXPECT_NEAR(frame.screen.depth[i], t, 2e-4) << "pixel " << x << "," << y;
        EXPECT_NEAR(frame.screen.value[i], iso, 1e-3);
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(frame.screen.normal[3 * i + k], -c.a[k] / alen, 1e-4);
        }
      }
    }
    EXPECT_GT(compared, 50u) << "dir " << c.dir[0] << "," << c.dir[1] << "," << c.dir[2];
  }
}

TEST(Raymarch, MultilinearFieldsGiveExactValuesAndGradients) {
  // Trilinear interpolation reproduces every multilinear polynomial (1, x, y, z, xy, yz, zx,
  // xyz): at the kernel's hit point the value must be the iso-value and the normal -grad/|grad|.
  const Dims dims{14, 11, 9};
  auto f = [](const Vec3& p) {
    const double x = p[0] - 6.2, y = p[1] - 4.7, z = p[2] - 3.9;
    return 0.8 * x - 0.5 * y + 0.3 * z + 0.11 * x * y - 0.07 * y * z + 0.05 * z * x +
           0.013 * x * y * z;
  };
  auto gradient = [](const Vec3& p) {
    const double x = p[0] - 6.2, y = p[1] - 4.7, z = p[2] - 3.9;
    return Vec3{0.8 + 0.11 * y + 0.05 * z + 0.013 * y * z,
                -0.5 + 0.11 * x - 0.07 * z + 0.013 * x * z,
                0.3 - 0.07 * y + 0.05 * x + 0.013 * x * y};
  };
  const Volume volume = sampled(dims, f);
  const KernelInfo& kernel = find_kernel("raymarch");
  std::size_t compared = 0;
  for (const IVec3& d : {IVec3{3, 1, -1}, IVec3{-1, 2, 2}, IVec3{1, -1, 4}}) {
    const View view(dims, d);
    const Screen screen = make_screen(view);
    RenderParams params;
    params.threshold = 0.4;
    params.step = 0.3;
    const KernelInput in{volume, view, screen, params};
    const Frame frame = render_frame(kernel, in, {});
    ASSERT_TRUE(verify_pixels(kernel, in, frame.screen).ok());
    const Vec3 u = view.unit_direction();
    for (int y = 0; y < screen.height; ++y) {
      for (int x = 0; x < screen.width; ++x) {
        const std::size_t i = frame.screen.at(x, y);
        if (!frame.screen.hit[i]) continue;
        const Vec3 o = screen.pixel_center(x, y);
        Vec3 p{};
        bool interior = true;
        for (int a = 0; a < 3; ++a) {
          p[a] = o[a] + frame.screen.depth[i] * u[a];
          interior = interior && p[a] > 0.01 && p[a] < static_cast<double>(dims[a] - 1) - 0.01;
        }
        if (!interior) continue;
        ++compared;
        EXPECT_NEAR(f(p), params.threshold, 1e-3) << "pixel " << x << "," << y;
        EXPECT_NEAR(frame.screen.value[i], params.threshold, 1e-3);
        Vec3 g = gradient(p);
        const double len = std::sqrt(dot(g, g));
        const double s = dot(g, u) > 0 ? -1.0 / len : 1.0 / len;
        for (int a = 0; a < 3; ++a) {
          EXPECT_NEAR(frame.screen.normal[3 * i + a], g[a] * s, 1e-3) << "pixel " << x << "," << y;
        }
      }
    }
  }
  EXPECT_GT(compared, 100u);
}

TEST(Raymarch, RayStartingInsideHitsAtTheBoxEntry) {
  const Dims dims{9, 6, 11};
  Volume volume(dims, DType::u8);
  for (std::uint64_t i = 0; i < volume.voxel_count(); ++i) volume.set(i, 10);
  const View view(dims, {2, -3, 1});
  const Screen screen = make_screen(view, 24);
  RenderParams params;
  params.threshold = 5;
  const KernelInput in{volume, view, screen, params};
  const KernelInfo& kernel = find_kernel("raymarch");
  VisitCounts visits(volume.voxel_count());
  const Frame frame = render_frame(kernel, in, {}, &visits);
  ASSERT_TRUE(verify_pixels(kernel, in, frame.screen).ok());
  const Vec3 u = view.unit_direction();
  std::size_t hits = 0;
  for (int y = 0; y < screen.height; ++y) {
    for (int x = 0; x < screen.width; ++x) {
      const Vec3 o = screen.pixel_center(x, y);
      double t_enter = 0, t_exit = std::numeric_limits<double>::infinity();
      int entry_axis = -1;
      for (int a = 0; a < 3; ++a) {
        double t0 = (-0.5 - o[a]) / u[a], t1 = (static_cast<double>(dims[a]) - 0.5 - o[a]) / u[a];
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > t_enter) {
          t_enter = t0;
          entry_axis = a;
        }
        t_exit = std::min(t_exit, t1);
      }
      const std::size_t i = frame.screen.at(x, y);
      ASSERT_EQ(frame.screen.hit[i] != 0, t_enter < t_exit) << "pixel " << x << "," << y;
      if (!frame.screen.hit[i]) continue;
      ++hits;
      EXPECT_NEAR(frame.screen.depth[i], t_enter, 1e-4);
      EXPECT_EQ(frame.screen.value[i], 10.0f);
      // Inside at the box entry: the visible surface is the entry face (a clipping plane).
      ASSERT_GE(entry_axis, 0);
      for (int a = 0; a < 3; ++a) {
        const float expected = a == entry_axis ? (u[a] > 0 ? -1.0f : 1.0f) : 0.0f;
        EXPECT_FLOAT_EQ(frame.screen.normal[3 * i + a], expected);
      }
    }
  }
  EXPECT_GT(hits, 20u);
  // One field evaluation per ray: the first sample hits.
  EXPECT_EQ(frame.counters.samples, frame.counters.rays_crossing);
  EXPECT_EQ(frame.counters.rays_hit, hits);
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < visits.size(); ++i) sum += visits[i];
  EXPECT_EQ(sum, frame.counters.samples);
}

TEST(Raymarch, VisitsCountEveryFieldEvaluation) {
  const Dims dims{12, 10, 8};
  const SphereField sphere{{5.6, 4.4, 3.7}, 3.0};
  const Volume volume = sampled(dims, sphere);
  const KernelInfo& kernel = find_kernel("raymarch");
  const View view(dims, {1, 2, -2});
  const Screen screen = make_screen(view);
  for (bool refine : {false, true}) {
    for (bool early : {true, false}) {
      RenderParams params;
      params.threshold = 0.0;
      params.step = 0.25;
      params.refine = refine;
      params.early_termination = early;
      const KernelInput in{volume, view, screen, params};
      VisitCounts visits(volume.voxel_count());
      const Frame frame = render_frame(kernel, in, {}, &visits);
      std::uint64_t sum = 0;
      for (std::size_t i = 0; i < visits.size(); ++i) sum += visits[i];
      EXPECT_EQ(sum, frame.counters.samples);
      const PixelReport report = verify_pixels(kernel, in, frame.screen);
      ASSERT_TRUE(report.ok()) << report.first_bad;
      ASSERT_GT(frame.counters.rays_hit, 0u);
      // March samples are what the replay records; bisection adds ~log2(h / 1e-4) per hit.
      const std::uint64_t refinement = frame.counters.samples - report.steps_total;
      if (refine) {
        EXPECT_GE(refinement, 11 * frame.counters.rays_hit);
        EXPECT_LE(refinement, 13 * frame.counters.rays_hit);
      } else {
        EXPECT_EQ(refinement, 0u);
      }
    }
  }
}

}  // namespace
}  // namespace drc
