// dda and dda_f64: agreement with the analytic ray-sphere depth, the entry-distance depth, the
// pixel invariants over many views, the holes and repeats of parallel pixel rays, and explicit
// hard rays (axis-aligned, +0/-0, denormal, through voxel corners, grazing the box) replayed
// through the kernels' own per-ray code (KernelInfo::trace).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/pixel_verify.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"

namespace drc {
namespace {

double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

// First intersection t >= 0 of the ray o + t u (|u| = 1) with the sphere, and the distance from
// the centre to the ray's line.
std::optional<double> sphere_entry(const Vec3& o, const Vec3& u, const Sphere& s, double& miss) {
  const Vec3 oc = sub(o, s.center);
  const double b = dot(oc, u);
  const double d2 = std::max(0.0, dot(oc, oc) - b * b);
  miss = std::sqrt(d2);
  const double disc = s.radius * s.radius - d2;
  if (disc < 0) return std::nullopt;
  return -b - std::sqrt(disc);
}

const char* const kDdaKernels[] = {"dda", "dda_f64"};

TEST(Dda, AgreesWithTheAnalyticSphere) {
  const Dims dims{48, 48, 48};
  const Sphere sphere{{23.3, 24.1, 22.7}, 16.0, 200};
  Scene scene;
  scene.name = "one sphere";
  scene.spheres.push_back(sphere);
  const Volume volume = voxelize(scene, dims);
  RenderParams params;
  params.threshold = 100;
  for (const char* name : kDdaKernels) {
    const KernelInfo& kernel = find_kernel(name);
    for (const IVec3& d : {IVec3{3, 5, -7}, IVec3{1, 1, 1}, IVec3{-2, 1, 0}, IVec3{0, 0, 1},
                           IVec3{7, -1, 2}, IVec3{-1, -1, -1}}) {
      const View view(dims, d);
      const Screen screen = make_screen(view);
      const KernelInput in{volume, view, screen, params};
      const Frame frame = render_frame(kernel, in, {});
      const std::string where = fmt::format("kernel {} dir ({},{},{})", name, d[0], d[1], d[2]);
      const PixelReport report = verify_pixels(kernel, in, frame.screen);
      ASSERT_TRUE(report.ok()) << report.first_bad;
      const Vec3 u = view.unit_direction();
      std::size_t compared = 0;
      double worst = 0;
      RayTrace trace;
      for (int y = 0; y < screen.height; ++y) {
        for (int x = 0; x < screen.width; ++x) {
          const Vec3 o = screen.pixel_center(x, y);
          double miss = 0;
          const std::optional<double> t = sphere_entry(o, u, sphere, miss);
          const std::size_t i = frame.screen.at(x, y);
          const bool hit = frame.screen.hit[i] != 0;
          // A voxel cube reaches sqrt(3)/2 from its centre: rays farther than that from the
          // surface have a known outcome.
          if (miss < sphere.radius - 0.87) {
            ASSERT_TRUE(hit) << where << " pixel " << x << "," << y;
          }
          if (miss > sphere.radius + 0.87) {
            ASSERT_FALSE(hit) << where << " pixel " << x << "," << y;
          }
          if (!hit || !t || miss > 0.7 * sphere.radius) continue;
          const double err = std::fabs(frame.screen.depth[i] - *t);
          worst = std::max(worst, err);
          ASSERT_LE(err, std::sqrt(3.0)) << where << " pixel " << x << "," << y;
          ++compared;
          // The depth is the entry distance into the hit voxel: the point lies on its surface.
          kernel.trace(in, o, u, trace);
          ASSERT_TRUE(trace.hit);
          // On a face the ray comes in through: offset -1/2 against the direction of travel.
          const IVec3& p = trace.voxels.back();
          double linf = 0;
          int face = 0;
          for (int a = 0; a < 3; ++a) {
            const double off =
                trace.origin[a] + trace.depth * trace.direction[a] - static_cast<double>(p[a]);
            linf = std::max(linf, std::fabs(off));
            if (std::fabs(std::fabs(off) - 0.5) < 1e-3 && off * trace.direction[a] < 0) face = 1;
          }
          ASSERT_NEAR(linf, 0.5, 1e-3) << where << " pixel " << x << "," << y;
          ASSERT_EQ(face, 1) << where << " pixel " << x << "," << y << ": not an entry face";
        }
      }
      EXPECT_GT(compared, 300u) << where;
      EXPECT_GT(worst, 0.05) << where << ": a voxelized sphere cannot be this exact";
    }
  }
}

TEST(Dda, PixelRaysLeaveHolesAndRepeats) {
  const Dims dims{32, 32, 32};
  const Volume volume = voxelize(make_scene("c60", dims, 1), dims);
  for (const char* name : kDdaKernels) {
    const KernelInfo& kernel = find_kernel(name);
    const View view(dims, {5, -3, 2});
    // The default screen (pitch just below 1 voxel) leaves repeats but no holes; at a pitch of
    // 1.15 voxel, about one ray per projected voxel, both appear.
    const Screen screen =
        make_screen(view, static_cast<int>(std::ceil(2.0 * view.bounding_radius() / 1.15)));
    RenderParams params;
    params.threshold = 100;
    params.early_termination = false;
    const KernelInput in{volume, view, screen, params};
    VisitCounts visits(volume.voxel_count());
    const Frame frame = render_frame(kernel, in, {}, &visits);
    const VisitReport report = visit_histogram(visits);
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < visits.size(); ++i) sum += visits[i];
    EXPECT_EQ(sum, frame.counters.voxels_tested) << name;
    EXPECT_GT(report.histogram[0], 0u) << name << ": no holes";
    EXPECT_GT(report.histogram[2] + report.histogram[3], 0u) << name << ": no repeats";
    EXPECT_EQ(frame.counters.rays_rectangle,
              static_cast<std::uint64_t>(screen.width) * static_cast<std::uint64_t>(screen.height));
    const PixelReport pixels = verify_pixels(kernel, in, frame.screen);
    EXPECT_TRUE(pixels.ok()) << pixels.first_bad;
    EXPECT_EQ(pixels.steps_total, frame.counters.voxels_tested) << name;
    EXPECT_EQ(pixels.rays_crossing, frame.counters.rays_crossing) << name;
  }
}

TEST(Dda, InvariantsHoldOverManyViewsAndShapes) {
  const std::vector<Dims> shapes = {{7, 5, 3}, {1, 1, 1}, {1, 6, 1}, {4, 4, 4}, {9, 2, 15}};
  const std::vector<IVec3> dirs = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},  {0, -1, 0},  {0, 0, 1},
                                   {0, 0, -1}, {1, 1, 0},  {0, -1, 1}, {1, 1, 1},   {-1, 1, -1},
                                   {2, 1, 0},  {3, -3, 1}, {1, 2, 3},  {-5, -7, 11}};
  std::size_t views = 0;
  for (const char* name : kDdaKernels) {
    const KernelInfo& kernel = find_kernel(name);
    for (const Dims& dims : shapes) {
      const Volume volume =
          random_volume(dims, 0.15, static_cast<std::uint64_t>(dims[0] * 131 + dims[2]));
      for (const IVec3& d : dirs) {
        const View view(dims, d);
        for (int width : {0, 5, 16}) {
          const Screen screen = make_screen(view, width);
          for (bool early : {true, false}) {
            RenderParams params;
            params.threshold = 128;
            params.early_termination = early;
            const KernelInput in{volume, view, screen, params};
            const Frame frame = render_frame(kernel, in, {});
            const PixelReport report = verify_pixels(kernel, in, frame.screen);
            ASSERT_TRUE(report.ok()) << report.first_bad;
            ASSERT_LE(static_cast<std::int64_t>(report.steps_max), dims[0] + dims[1] + dims[2] - 2)
                << view.describe();
            ++views;
          }
        }
      }
    }
  }
  EXPECT_EQ(views, 2u * 5 * 14 * 3 * 2);
}

TEST(Dda, AxisAlignedRaysVisitOneFullColumn) {
  const Dims dims{7, 5, 3};
  const Volume volume(dims, DType::u8);  // empty: every ray walks to its exit
  for (const char* name : kDdaKernels) {
    const KernelInfo& kernel = find_kernel(name);
    for (int axis = 0; axis < 3; ++axis) {
      for (int sign : {1, -1}) {
        IVec3 d{0, 0, 0};
        d[axis] = sign;
        const View view(dims, d);
        const Screen screen = make_screen(view);
        RenderParams params;
        const KernelInput in{volume, view, screen, params};
        RayTrace tr;
        std::size_t crossing = 0;
        for (int y = 0; y < screen.height; ++y) {
          for (int x = 0; x < screen.width; ++x) {
            kernel.trace(in, screen.pixel_center(x, y), view.unit_direction(), tr);
            ASSERT_EQ(check_trace(tr, dims), "") << name << " " << view.describe();
            if (!tr.crossed) continue;
            ++crossing;
            ASSERT_EQ(static_cast<std::int64_t>(tr.voxels.size()), dims[axis]) << view.describe();
            for (std::size_t s = 0; s < tr.voxels.size(); ++s) {
              const std::int64_t expected = sign > 0
                                                ? static_cast<std::int64_t>(s)
                                                : dims[axis] - 1 - static_cast<std::int64_t>(s);
              ASSERT_EQ(tr.voxels[s][axis], expected);
              for (int b = 0; b < 3; ++b) {
                if (b != axis) {
                  ASSERT_EQ(tr.voxels[s][b], tr.voxels[0][b]);
                }
              }
            }
          }
        }
        EXPECT_GT(crossing, 0u) << name << " " << view.describe();
      }
    }
  }
}

// Explicit rays, given as origin and direction, through the kernel's per-ray code.
class DdaHardRays : public ::testing::TestWithParam<const char*> {
 protected:
  DdaHardRays()
      : volume_(dims_, DType::u8), view_(dims_, {1, 0, 0}), screen_(make_screen(view_, 2)) {
    params_.early_termination = false;  // walk to the exit
  }
  RayTrace trace(const Vec3& o, const Vec3& u) const {
    const KernelInput in{volume_, view_, screen_, params_};
    RayTrace tr;
    find_kernel(GetParam()).trace(in, o, u, tr);
    return tr;
  }
  bool is_float() const { return std::string(GetParam()) == "dda"; }
  bool subnormal_in_kernel_type(double v) const {
    return is_float() ? std::fpclassify(static_cast<float>(v)) == FP_SUBNORMAL
                      : std::fpclassify(v) == FP_SUBNORMAL;
  }
  std::string sound(const RayTrace& tr, std::uint64_t* ties = nullptr) const {
    return check_trace(tr, dims_, ties);
  }

  const Dims dims_{6, 5, 4};
  Volume volume_;
  View view_;
  Screen screen_;
  RenderParams params_;
};

TEST_P(DdaHardRays, ZeroAndNegativeZeroComponents) {
  const double nz = -0.0;
  // Along +x, inside the y and z slabs: six voxels entered at exact half-integers.
  RayTrace tr = trace({-2, 2, 1}, {1, 0, nz});
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
  EXPECT_TRUE(std::signbit(tr.direction[2]));
  for (std::size_t s = 0; s < 6; ++s) {
    EXPECT_EQ(tr.voxels[s], (IVec3{static_cast<std::int64_t>(s), 2, 1}));
    EXPECT_EQ(tr.t[s], 1.5 + static_cast<double>(s));
  }
  EXPECT_EQ(tr.t_exit, 7.5);
  // Along -x with origin on internal voxel boundaries in y and z.
  tr = trace({10, 2.5, 1.5}, {-1, nz, 0});
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
  EXPECT_EQ(tr.voxels.front(), (IVec3{5, 3, 2}));
  EXPECT_EQ(tr.voxels.back(), (IVec3{0, 3, 2}));
  // Lying in the box's faces y = -1/2 and z = n2 - 1/2: the closed box is entered.
  tr = trace({-2, -0.5, 3.5}, {1, 0, nz});
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
  EXPECT_EQ(tr.voxels.front(), (IVec3{0, 0, 3}));
  // Just outside a face: a miss.
  const double below =
      is_float() ? static_cast<double>(std::nextafter(-0.5f, -1.0f)) : std::nextafter(-0.5, -1.0);
  tr = trace({-2, below, 1}, {1, nz, 0});
  ASSERT_EQ(sound(tr), "");
  EXPECT_FALSE(tr.crossed);
  EXPECT_TRUE(tr.voxels.empty());
  // Only the third component non-zero, negative.
  tr = trace({2, 2, 10}, {nz, nz, -1});
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 4u);
  EXPECT_EQ(tr.voxels.front(), (IVec3{2, 2, 3}));
  EXPECT_EQ(tr.voxels.back(), (IVec3{2, 2, 0}));
}

TEST_P(DdaHardRays, DenormalComponents) {
  const Vec3 u = is_float() ? Vec3{1, 1e-40, -1e-41} : Vec3{1, 5e-324, -1e-310};
  // Origin on internal boundaries in y and z: the denormal components decide the voxel ahead.
  RayTrace tr = trace({-2, 2.5, 1.5}, u);
  ASSERT_TRUE(subnormal_in_kernel_type(tr.direction[1]));
  ASSERT_TRUE(subnormal_in_kernel_type(tr.direction[2]));
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
  for (std::size_t s = 0; s < 6; ++s) {
    EXPECT_EQ(tr.voxels[s], (IVec3{static_cast<std::int64_t>(s), 3, 1}));
    EXPECT_TRUE(std::isfinite(tr.t[s]));
  }
  // The same from inside the slabs, and with the denormals on the major axis's neighbours only.
  tr = trace({-2, 2.0, 1.0}, u);
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
  tr = trace({7, 4.5, 0.5}, {-u[0], -u[1], u[2]});
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
  EXPECT_EQ(tr.voxels.front(), (IVec3{5, 4, 0}));  // moving down from the boundaries 4.5, 0.5
  // A tiny but normal direction: t is huge, the walk is the same.
  tr = trace({-2, 2.0, 1.0}, {1e-30, 0, 0});
  ASSERT_EQ(sound(tr), "");
  ASSERT_EQ(tr.voxels.size(), 6u);
}

TEST_P(DdaHardRays, ThroughVoxelCorners) {
  const double k = 1.0 / std::sqrt(3.0);
  // The main diagonal through the corners (i + 1/2, i + 1/2, i + 1/2): 3-way ties at each.
  struct Case {
    Vec3 o, u;
    IVec3 first, last;
  };
  const Case cases[] = {
      {{-1.5, -1.5, -1.5}, {k, k, k}, {0, 0, 0}, {3, 3, 3}},
      {{4.5, 4.5, 4.5}, {-k, -k, -k}, {3, 3, 3}, {0, 0, 0}},
      {{-1.5, 4.5, -1.5}, {k, -k, k}, {0, 3, 0}, {3, 0, 3}},
  };
  for (const Case& c : cases) {
    const RayTrace tr = trace(c.o, c.u);
    std::uint64_t ties = 0;
    ASSERT_EQ(sound(tr, &ties), "");
    ASSERT_EQ(tr.voxels.size(), 10u);  // 1 + 3 corners x 3 unit steps
    EXPECT_EQ(ties, 6u);               // the 2nd and 3rd step at each corner share its t
    EXPECT_EQ(tr.voxels.front(), c.first);
    EXPECT_EQ(tr.voxels.back(), c.last);
  }
  // A face diagonal inside the face y = -1/2 through edges: 2-way ties.
  const double e = 1.0 / std::sqrt(2.0);
  const RayTrace tr = trace({-1.5, -0.5, -1.5}, {e, 0, e});
  std::uint64_t ties = 0;
  ASSERT_EQ(sound(tr, &ties), "");
  EXPECT_EQ(tr.voxels.size(), 7u);  // 1 + 3 inner edges x 2 steps; the 4th edge is the z exit
  EXPECT_EQ(ties, 3u);
  EXPECT_EQ(tr.voxels.back(), (IVec3{3, 0, 3}));
}

// The tie rule (dda.cpp: at an exact edge or corner crossing the walk steps one axis at a time,
// lowest axis first) along whole paths, voxel by voxel, not only counts and end voxels.
TEST_P(DdaHardRays, TiesGoToTheLowestAxisFirstAlongThePath) {
  struct Case {
    Vec3 o, u;
    IVec3 first;
    std::vector<int> axes;  // the tied axes stepped at each crossing, in order
    int crossings;
  };
  const double k = 1.0 / std::sqrt(3.0), e = 1.0 / std::sqrt(2.0);
  const Case cases[] = {
      {{-1.5, -1.5, -1.5}, {k, k, k}, {0, 0, 0}, {0, 1, 2}, 3},  // 3-way ties, ascending
      {{4.5, 4.5, 4.5}, {-k, -k, -k}, {3, 3, 3}, {0, 1, 2}, 3},  // descending
      {{-1.5, 4.5, -1.5}, {k, -k, k}, {0, 3, 0}, {0, 1, 2}, 3},  // mixed signs
      {{-1.5, -0.5, -1.5}, {e, 0, e}, {0, 0, 0}, {0, 2}, 3},     // x and z tie
      {{2.0, -1.5, -1.5}, {0, e, e}, {2, 0, 0}, {1, 2}, 3},      // y and z tie
  };
  for (const Case& c : cases) {
    const RayTrace tr = trace(c.o, c.u);
    ASSERT_EQ(sound(tr), "");
    std::vector<IVec3> voxels{c.first};
    std::vector<int> axes{-1};
    for (int n = 0; n < c.crossings; ++n) {
      for (const int a : c.axes) {
        IVec3 p = voxels.back();
        p[a] += c.u[a] > 0 ? 1 : -1;
        voxels.push_back(p);
        axes.push_back(a);
      }
    }
    EXPECT_EQ(tr.voxels, voxels) << GetParam() << " u (" << c.u[0] << "," << c.u[1] << "," << c.u[2]
                                 << ")";
    EXPECT_EQ(tr.step_axis, axes);
  }
}

TEST_P(DdaHardRays, GrazingTheBox) {
  const double e = 1.0 / std::sqrt(2.0);
  // Through the box edge (x, y) = (-1/2, -1/2) from outside: touches, at most a corner voxel.
  RayTrace tr = trace({-1.5, 0.5, 1.0}, {e, -e, 0});
  ASSERT_EQ(sound(tr), "");
  EXPECT_LE(tr.voxels.size(), 2u);
  // Along a box edge (y = -1/2, z = -1/2), inside the closed box.
  tr = trace({-3, -0.5, -0.5}, {1, 0, 0});
  ASSERT_EQ(sound(tr), "");
  EXPECT_EQ(tr.voxels.size(), 6u);
  // Nearly parallel to a face, entering through it at a shallow angle.
  tr = trace({-1, -0.5000001, 2}, {0.99999, 1e-5, 0});
  ASSERT_EQ(sound(tr), "");
  EXPECT_LE(tr.voxels.size(), 7u);
}

TEST_P(DdaHardRays, LatticeRaysThroughEdgesAndCornersOfTheSurface) {
  // Rays aimed exactly (in real numbers) at voxel corners on the box surface, along small integer
  // directions: the entry point lands on internal boundaries and its rounding picks the side.
  std::uint64_t rays = 0, ties = 0;
  for (int a = -2; a <= 2; ++a) {
    for (int b = -2; b <= 2; ++b) {
      for (int c = -2; c <= 2; ++c) {
        if (a == 0 && b == 0 && c == 0) continue;
        const double len = std::sqrt(double(a * a + b * b + c * c));
        const Vec3 u{a / len, b / len, c / len};
        for (int face = 0; face < 3; ++face) {
          for (std::int64_t i = 0; i <= dims_[(face + 1) % 3]; ++i) {
            for (std::int64_t j = 0; j <= dims_[(face + 2) % 3]; ++j) {
              Vec3 corner{};
              corner[face] = (u[face] >= 0 ? 0.0 : static_cast<double>(dims_[face])) - 0.5;
              corner[(face + 1) % 3] = static_cast<double>(i) - 0.5;
              corner[(face + 2) % 3] = static_cast<double>(j) - 0.5;
              const Vec3 o{corner[0] - 3 * u[0], corner[1] - 3 * u[1], corner[2] - 3 * u[2]};
              const RayTrace tr = trace(o, u);
              ASSERT_EQ(sound(tr, &ties), "")
                  << GetParam() << " o (" << o[0] << "," << o[1] << "," << o[2] << ") u (" << a
                  << "," << b << "," << c << ")";
              ++rays;
            }
          }
        }
      }
    }
  }
  EXPECT_GT(rays, 10000u);
  EXPECT_GT(ties, 1000u);  // exact edge crossings do occur
}

INSTANTIATE_TEST_SUITE_P(Kernels, DdaHardRays, ::testing::Values("dda", "dda_f64"));

TEST(PixelVerify, CatchesBrokenTracesAndImages) {
  const Dims dims{4, 4, 4};
  RayTrace tr;
  tr.crossed = true;
  tr.t_enter = 0.5;
  tr.t_exit = 4.5;
  tr.step_bound = 15;
  tr.six_connected = true;
  tr.direction = {1, 1, 0};
  tr.voxels = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}};
  tr.t = {0.5, 1.0, 1.5};
  tr.step_axis = {-1, 0, 1};
  EXPECT_EQ(check_trace(tr, dims), "");
  RayTrace bad = tr;
  bad.voxels[2] = {2, 1, 0};  // a diagonal step
  EXPECT_NE(check_trace(bad, dims), "");
  bad = tr;
  bad.t[2] = 0.9;  // t goes back
  EXPECT_NE(check_trace(bad, dims), "");
  bad = tr;
  bad.t[2] = 1.0;  // an edge tie along two distinct axes is fine...
  EXPECT_EQ(check_trace(bad, dims), "");
  bad.voxels[2] = {2, 0, 0};  // ...a repeat along the same axis is a stall
  bad.step_axis[2] = 0;
  EXPECT_NE(check_trace(bad, dims), "");
  bad = tr;  // a run of equal t along x, y, y: the second y is a stall
  bad.voxels = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 2, 0}};
  bad.t = {0.5, 1.0, 1.0, 1.0};
  bad.step_axis = {-1, 0, 1, 1};
  EXPECT_NE(check_trace(bad, dims).find("stall"), std::string::npos);
  bad = tr;  // an edge tie taken highest axis first: y, then x
  bad.voxels = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  bad.t = {0.5, 1.0, 1.0};
  bad.step_axis = {-1, 1, 0};
  EXPECT_NE(check_trace(bad, dims).find("lowest axis first"), std::string::npos);
  bad = tr;
  bad.voxels[2] = {1, -1, 0};  // backwards and outside
  EXPECT_NE(check_trace(bad, dims), "");
  bad = tr;
  bad.step_bound = 2;
  EXPECT_NE(check_trace(bad, dims), "");
  bad = tr;
  bad.t[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(check_trace(bad, dims), "");

  // A NaN in the screen image is reported with kernel, direction, dims and pixel.
  const Volume volume(dims, DType::u8);
  const View view(dims, {1, 2, 3});
  const Screen screen = make_screen(view, 6);
  const KernelInput in{volume, view, screen, RenderParams{}};
  const KernelInfo& kernel = find_kernel("dda");
  Frame frame = render_frame(kernel, in, {});
  EXPECT_TRUE(verify_pixels(kernel, in, frame.screen).ok());
  Frame broken = frame;  // a miss must have depth -1
  const std::size_t miss = frame.screen.at(0, 0);
  ASSERT_EQ(frame.screen.hit[miss], 0);
  broken.screen.depth[miss] = 0.0f;
  EXPECT_FALSE(verify_pixels(kernel, in, broken.screen).ok());
  frame.screen.value[frame.screen.at(4, 2)] = std::numeric_limits<float>::infinity();
  const PixelReport report = verify_pixels(kernel, in, frame.screen);
  EXPECT_FALSE(report.ok());
  EXPECT_NE(report.first_bad.find("kernel dda dir (1,2,3) dims 4x4x4"), std::string::npos)
      << report.first_bad;
  EXPECT_NE(report.first_bad.find("pixel (4,2)"), std::string::npos) << report.first_bad;
}

// The per-pixel invariants refuse each broken pixel of a correct frame: a normal facing away from
// the viewer, a normal that is not unit, a hit with negative depth, a shade outside [0, 1].
TEST(PixelVerify, RefusesBrokenPixelsOfACorrectFrame) {
  const Dims dims{6, 6, 6};
  Volume volume(dims, DType::u8);
  for (std::size_t i = 0; i < volume.voxel_count(); ++i) volume.set(i, 200);
  const View view(dims, {1, 2, 3});
  const Screen screen = make_screen(view, 12);
  const KernelInput in{volume, view, screen, RenderParams{}};
  const KernelInfo& kernel = find_kernel("dda");
  const Frame frame = render_frame(kernel, in, {});
  ASSERT_TRUE(verify_pixels(kernel, in, frame.screen).ok());
  const Vec3 u = view.unit_direction();
  const auto& n = frame.screen.normal;
  std::size_t hit = 0;  // a hit pixel whose normal clearly faces the viewer
  while (hit < frame.screen.hit.size() &&
         (!frame.screen.hit[hit] ||
          n[3 * hit] * u[0] + n[3 * hit + 1] * u[1] + n[3 * hit + 2] * u[2] > -0.1)) {
    ++hit;
  }
  ASSERT_LT(hit, frame.screen.hit.size()) << "no pixel hits: the test is vacuous";
  auto refused = [&](const std::function<void(ScreenImage&)>& defect, const char* what) {
    Frame broken = frame;
    defect(broken.screen);
    const PixelReport r = verify_pixels(kernel, in, broken.screen);
    EXPECT_FALSE(r.ok()) << what;
    EXPECT_NE(r.first_bad.find(what), std::string::npos) << r.first_bad;
  };
  refused(
      [&](ScreenImage& s) {
        for (int k = 0; k < 3; ++k) s.normal[3 * hit + k] = -s.normal[3 * hit + k];
      },
      "faces away from the viewer");
  refused(
      [&](ScreenImage& s) {
        for (int k = 0; k < 3; ++k) s.normal[3 * hit + k] *= 2;
      },
      "normal length");
  refused([&](ScreenImage& s) { s.depth[hit] = -0.5f; }, "negative depth");
  refused([&](ScreenImage& s) { s.shade[hit] = 1.5f; }, "not in [0, 1]");
}

}  // namespace
}  // namespace drc
