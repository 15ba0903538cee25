// The image stages (harness/render/stages.cpp) against their reference definition
// (tests/support/reference_stages.hpp: the per-pixel serial code they replaced):
// - bit for bit for the nearest warp, every normal mode (none, forward, central, gradient) and
//   shading (none, Lambert, grey), first hit and the projections, ray- and pixel-space kernels, on
//   views that include axis-aligned ones (pixel centres on exact rounding ties, so the stepped map
//   hands pixels to nearest_ray) and a direction near the set-up limit (the z-buffer tables'
//   inexact case);
// - the bilinear warp within the stepped map's margin: it weighs the stepped ray coordinates,
//   which differ from the reference's in the last bits;
// - the same bits for 1, 2 and 4 threads and any cast grain, and for a Frame reused across
//   frames with other projections and stages in between (the screen is not cleared between
//   frames: the warp writes every pixel);
// - no allocation in a steady frame's image stages.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/verify_sweep.hpp"
#include "tests/support/reference_stages.hpp"

// Counts operator new while g_counting is set (the allocation test below); otherwise malloc.
namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
// The nothrow form too (std::stable_sort's temporary buffer uses it): its delete is the one above,
// so it must take its memory from malloc as well (ASan: alloc-dealloc-mismatch otherwise).
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}

namespace drc {
namespace {

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return false;
  return a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// First differing pixel of two screens, or "" if they are bit-identical.
std::string screen_difference(const ScreenImage& got, const ScreenImage& want) {
  if (got.width != want.width || got.height != want.height) return "sizes differ";
  const auto n = static_cast<std::size_t>(want.width) * want.height;
  for (std::size_t i = 0; i < n; ++i) {
    bool normal_same = std::memcmp(&got.normal[3 * i], &want.normal[3 * i], 3 * sizeof(float)) == 0;
    if (got.hit[i] != want.hit[i] || std::memcmp(&got.depth[i], &want.depth[i], 4) != 0 ||
        std::memcmp(&got.value[i], &want.value[i], 4) != 0 ||
        std::memcmp(&got.shade[i], &want.shade[i], 4) != 0 || !normal_same) {
      return fmt::format(
          "pixel ({}, {}): hit {} vs {}, depth {} vs {}, value {} vs {}, shade {} vs {}, normal "
          "({}, {}, {}) vs ({}, {}, {})",
          i % want.width, i / want.width, got.hit[i], want.hit[i], got.depth[i], want.depth[i],
          got.value[i], want.value[i], got.shade[i], want.shade[i], got.normal[3 * i],
          got.normal[3 * i + 1], got.normal[3 * i + 2], want.normal[3 * i], want.normal[3 * i + 1],
          want.normal[3 * i + 2]);
    }
  }
  if (!same_bits(got.rgb, want.rgb)) return "rgb differs";
  return "";
}

// The reference's screen for the frame `cast` left (the reference expects a cleared screen).
ScreenImage reference_screen(const KernelInfo& kernel, const KernelInput& in, const Frame& cast,
                             const ImageEffects& effects) {
  Frame f;
  f.rays = cast.rays;
  f.screen = cast.screen;
  if (kernel.space == IndexSpace::rays) f.screen.reset(in.screen.width, in.screen.height);
  reference::finish_screen(kernel, in, f, effects);
  return f.screen;
}

struct Case {
  const char* kernel;
  Projection projection;
  ImageEffects effects;
};

std::vector<Case> nearest_cases() {
  std::vector<Case> cases;
  for (const char* k : {"fr_ray", "fr_slice", "dda", "raymarch"}) {
    for (NormalMode n : {NormalMode::none, NormalMode::zbuffer_forward, NormalMode::zbuffer_central,
                         NormalMode::gradient}) {
      for (Shading s : {Shading::none, Shading::lambert, Shading::grey}) {
        cases.push_back({k, Projection::first_hit, {n, Warp::nearest, s}});
      }
    }
  }
  for (Projection p : {Projection::mip, Projection::xray, Projection::composite}) {
    cases.push_back({"fr_ray", p, default_effects(p)});
    cases.push_back({"fr_ray", p, {NormalMode::none, Warp::nearest, Shading::none}});
  }
  return cases;
}

const IVec3 kDirections[] = {{1, 0, 0},  {0, -1, 0},       {0, 0, 1},   {1, 1, 1},  {-1, 1, -1},
                             {3, -5, 2}, {1024, 300, 200}, {-7, 3, 11}, {2, 0, -5}, {-40, -31, 17}};

Volume test_volume() {
  const Dims dims{24, 20, 18};
  return voxelize(make_scene("c60", dims, 3), dims);
}

void expect_reference(const Volume& volume, const IVec3& d, int size, const Case& c,
                      std::uint64_t* fallbacks = nullptr) {
  const KernelInfo& kernel = find_kernel(c.kernel);
  const View view(volume.dims(), d);
  const Screen screen = make_screen(view, size);
  RenderParams params;
  params.projection = c.projection;
  complete_params(params, volume);
  if ((kernel.projections & projection_bit(c.projection)) == 0) return;
  const KernelInput in{volume, view, screen, params};
  const std::string ctx = fmt::format(
      "kernel {} dir ({},{},{}) projection {} normals {} warp {} shading {}", c.kernel, d[0], d[1],
      d[2], projection_name(c.projection), normal_mode_name(c.effects.normals),
      warp_name(c.effects.warp), shading_name(c.effects.shading));
  Frame frame = render_frame(kernel, in, {}, nullptr, c.effects);
  const ScreenImage want = reference_screen(kernel, in, frame, c.effects);
  EXPECT_EQ(screen_difference(frame.screen, want), "") << ctx;
  if (fallbacks != nullptr) *fallbacks += frame.stage_buffers.nearest_fallbacks();
  for (int threads : {2, 4}) {
    const ThreadLimit limit(threads);
    Frame again = render_frame(kernel, in, {3, Partitioner::simple}, nullptr, c.effects);
    EXPECT_EQ(screen_difference(again.screen, want), "") << ctx << " threads " << threads;
  }
}

TEST(ImageStages, NearestEqualsReferenceBitForBit) {
  const Volume volume = test_volume();
  std::uint64_t fallbacks = 0;
  for (const IVec3& d : kDirections) {
    for (const Case& c : nearest_cases()) expect_reference(volume, d, 0, c, &fallbacks);
  }
  // Axis-aligned views put pixel centres on exact rounding ties: the stepped map must have handed
  // those to nearest_ray (otherwise this test would not cover that path).
  EXPECT_GT(fallbacks, 0u);
}

// The warp tells a hit from a miss by the payload depth (-1: a miss). A hit's depth is at least 0
// less rounding (its point lies in the volume's bounding box, inside the depth origin's sphere);
// entry depths, half a voxel or more in front of the centres, are the smallest, and a full
// volume's front voxels the closest to 0: every pixel must hit as in centre mode.
TEST(ImageStages, EntryDepthsHitAsCentreDepths) {
  for (const Dims& dims : {Dims{5, 5, 5}, Dims{4, 7, 3}}) {
    Volume volume(dims, DType::u8);
    std::fill_n(volume.data<std::uint8_t>(), volume.voxel_count(), std::uint8_t{255});
    for (const IVec3& d : {IVec3{1, 1, 1}, IVec3{-3, 5, 7}, IVec3{0, 0, -1}, IVec3{2, -1, 9}}) {
      const View view(dims, d);
      const Screen screen = make_screen(view);
      const KernelInput in{volume, view, screen, RenderParams{}};
      ImageEffects centre;
      centre.normals = NormalMode::none;
      centre.shading = Shading::none;
      ImageEffects entry = centre;
      entry.fr_depth = FrDepth::entry;
      const Frame fc = render_frame(find_kernel("fr_ray"), in, {}, nullptr, centre);
      const Frame fe = render_frame(find_kernel("fr_ray"), in, {}, nullptr, entry);
      const std::string where =
          fmt::format("dims {}x{}x{} dir {},{},{}", dims[0], dims[1], dims[2], d[0], d[1], d[2]);
      ASSERT_EQ(fc.screen.hit, fe.screen.hit) << where;
      ASSERT_EQ(fc.screen.shade, fe.screen.shade) << where;
      float lowest = std::numeric_limits<float>::max();
      std::size_t hits = 0;
      for (std::size_t i = 0; i < fe.screen.hit.size(); ++i) {
        if (!fe.screen.hit[i]) continue;
        ++hits;
        lowest = std::min(lowest, fe.screen.depth[i]);
      }
      ASSERT_GT(hits, 0u) << where;
      EXPECT_GE(lowest, 0.0f) << where;
    }
  }
}

TEST(ImageStages, NonCubicRandomVolumeAndScreenSizes) {
  const Volume volume = random_volume({37, 23, 29}, 0.02, 12345);
  for (const IVec3& d : {IVec3{-5, 11, 2}, IVec3{0, 0, -1}, IVec3{9, 9, -9}}) {
    for (int size : {1, 7, 64}) {
      for (const Case& c : nearest_cases()) {
        if (std::string(c.kernel) != "fr_ray" && std::string(c.kernel) != "dda") continue;
        expect_reference(volume, d, size, c);
      }
    }
  }
}

TEST(ImageStages, DirectionNearTheSetupLimit) {
  // |d| ~ 2^45 on a 6^3 volume: zbuffer_point's numerator times w passes 2^53, so the z-buffer
  // tables are not exact and the stages call zbuffer_point itself.
  const Dims dims{6, 6, 6};
  const Volume volume = random_volume(dims, 0.3, 7);
  const IVec3 d{(std::int64_t{1} << 45) + 1, (std::int64_t{1} << 44) + 3, -(std::int64_t{1} << 43)};
  HitPoints points;
  points.reset(View(dims, d));
  EXPECT_FALSE(points.exact());
  for (const Case& c : nearest_cases()) {
    if (std::string(c.kernel) == "fr_ray") expect_reference(volume, d, 0, c);
  }
}

TEST(ImageStages, HitPointsEqualZbufferPoints) {
  const Volume volume = test_volume();
  for (const IVec3& d : kDirections) {
    const View view(volume.dims(), d);
    HitPoints points;
    points.reset(view);
    ASSERT_TRUE(points.exact());
    for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); k1 += 3) {
      for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); k2 += 2) {
        const RaySpan span = view.ray_span(k1, k2);
        for (std::int64_t x = span.entry; x <= span.exit; ++x) {
          const Vec3 a = points.point(k1, k2, x), b = zbuffer_point(view, k1, k2, x);
          ASSERT_EQ(std::memcmp(a.data(), b.data(), sizeof a), 0) << k1 << "," << k2 << "," << x;
          ASSERT_EQ(points.voxel(k1, k2, x), view.denormalize(view.voxel_at(k1, k2, x)));
        }
      }
    }
  }
}

// The hit depth from per-axis tables is View::continuous_depth of the hit voxel bit for bit, at
// unit and at anisotropic spacing, and the vectorized row form gives the same floats (-1 for a
// miss, hit_x -1).
TEST(ImageStages, VoxelDepthTablesEqualContinuousDepth) {
  const Volume volume = test_volume();
  for (const Vec3& spacing : {Vec3{1, 1, 1}, Vec3{0.7, 1.0, 2.5}}) {
    for (const IVec3& d : kDirections) {
      const View view(volume.dims(), d, spacing);
      HitPoints points;
      points.reset(view);
      for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); k1 += 3) {
        std::vector<std::int32_t> hit_x;
        std::vector<float> want;
        for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
          const RaySpan span = view.ray_span(k1, k2);
          // One voxel per ray, the middle of its span; a miss where the ray has none.
          const std::int64_t x = span.entry <= span.exit ? (span.entry + span.exit) / 2 : -1;
          hit_x.push_back(static_cast<std::int32_t>(x));
          if (x < 0) {
            want.push_back(-1.0f);
            continue;
          }
          const IVec3 v = points.voxel(k1, k2, x);
          const double ref = view.continuous_depth(
              {static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2])});
          const double got = points.voxel_depth(k1, k2, x);
          ASSERT_EQ(std::memcmp(&ref, &got, sizeof ref), 0) << k1 << "," << k2 << "," << x;
          want.push_back(static_cast<float>(ref));
        }
        std::vector<float> row(hit_x.size(), 7.0f);
        points.voxel_depth_row(k1, view.k2_min(), hit_x.size(), hit_x.data(), row.data());
        ASSERT_EQ(std::memcmp(row.data(), want.data(), row.size() * sizeof(float)), 0) << k1;
      }
    }
  }
}

// The pixel-to-ray map's float pass (AVX-512) against its double map and against nearest_ray:
// the same slot for every pixel and the same count of pixels handed to nearest_ray, on random
// views and screens (coarse to 1200^2, volumes to 1024^3) and on screens moved off exact halves
// by a few eps() to a few float ulps, where a float pass with too narrow a margin misrounds.
TEST(ImageStages, FloatMapEqualsDoubleMapAndNearestRay) {
  std::uint64_t pixels = 0, checked = 0, redone = 0;
  auto check = [&](const View& view, const Screen& screen) {
    RayImage rays;  // only the rectangle: nearest_slots reads no ray
    rays.k1_min = view.k1_min();
    rays.k2_min = view.k2_min();
    rays.rows = view.k1_count();
    rays.cols = view.k2_count();
    const PixelRayMap map(view, screen);
    const auto w = static_cast<std::size_t>(screen.width);
    std::vector<std::int32_t> got(w), want(w);
    for (int y = 0; y < screen.height; ++y) {
      const int n = map.nearest_slots(y, rays, got.data());
      ASSERT_EQ(n, map.nearest_slots_double(y, rays, want.data())) << view.describe() << " y " << y;
      ASSERT_EQ(got, want) << view.describe() << " width " << screen.width << " y " << y;
      pixels += w;
      redone += static_cast<std::uint64_t>(n);
      if (y % 5 != 0) continue;
      for (int x = 0; x < screen.width; ++x, ++checked) {
        const auto k = nearest_ray(view, screen.pixel_center(x, y));
        const std::int64_t r = k[0] - rays.k1_min, c = k[1] - rays.k2_min;
        const std::int32_t slot = r >= 0 && r < rays.rows && c >= 0 && c < rays.cols
                                      ? static_cast<std::int32_t>(r * rays.cols + c)
                                      : -1;
        ASSERT_EQ(got[static_cast<std::size_t>(x)], slot)
            << view.describe() << " " << x << "," << y;
      }
    }
  };
  std::uint64_t state = 2026;
  auto next = [&](std::int64_t lo, std::int64_t hi) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return lo + static_cast<std::int64_t>((state >> 33) % static_cast<std::uint64_t>(hi - lo + 1));
  };
  for (int trial = 0; trial < 40; ++trial) {
    const Dims dims{next(1, 1024), next(1, 1024), next(1, 300)};
    IVec3 d{next(-20, 20), next(-20, 20), next(-20, 20)};
    if (trial % 4 == 0) d = {0, 0, next(0, 1) != 0 ? 1 : -1};
    if (d == IVec3{0, 0, 0}) d = {1, 2, 3};
    const View view(dims, d);
    const int sizes[] = {0, 1, 3, 17, 100, 500, 1200};
    check(view, make_screen(view, sizes[trial % 7]));
  }
  // Screens on exact halves (axis-aligned and (2,1,0)-like views of even and odd volumes), moved
  // along e1 and e2 by offsets from a few eps() to past the float pass's error bound.
  for (const IVec3& d : {IVec3{0, 0, 1}, IVec3{0, -1, 0}, IVec3{2, 1, 0}, IVec3{4, 0, 2}}) {
    for (const Dims& dims : {Dims{64, 64, 64}, Dims{37, 90, 23}, Dims{512, 512, 512}}) {
      const View view(dims, d);
      const Screen base = make_screen(view);
      const double eps = PixelRayMap(view, base).eps();
      for (double off : {1.5 * eps, 4 * eps, 30 * eps, 3e-7, 1e-6, 3e-6, 1e-5, 1e-4}) {
        for (double sign : {1.0, -1.0}) {
          Screen s = base;
          for (int a = 0; a < 3; ++a) s.origin[a] += sign * off * (s.e1[a] + 0.5 * s.e2[a]);
          check(view, s);
        }
      }
    }
  }
  EXPECT_GT(redone, 0u);  // the exact halves reach nearest_ray
  EXPECT_GT(checked, 1000000u) << pixels;
}

// The nearest warp maps and gathers only PixelRayMap::pixels_near the rays holding the hits: no
// pixel outside those pixels may have its nearest ray (nearest_ray's) in the rectangle, and the
// pixels kept lie near it (within a ray and three pixel steps), on random views, screens (coarse
// to much finer than the rays) and rectangles (single rays to the whole ray image).
TEST(ImageStages, PixelsNearHoldEveryPixelWhoseRayIsInTheRectangle) {
  std::uint64_t state = 1999;
  auto next = [&](std::int64_t lo, std::int64_t hi) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return lo + static_cast<std::int64_t>((state >> 33) % static_cast<std::uint64_t>(hi - lo + 1));
  };
  std::uint64_t outside = 0, kept = 0, empty_rows = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Dims dims{next(1, 300), next(1, 300), next(1, 200)};
    IVec3 d{next(-9, 9), next(-9, 9), next(-9, 9)};
    if (trial % 5 == 0) d = {0, next(0, 1) != 0 ? 1 : -1, 0};
    if (d == IVec3{0, 0, 0}) d = {3, 1, 2};
    const View view(dims, d);
    const int sizes[] = {0, 7, 60, 400, 900};
    const Screen screen = make_screen(view, sizes[trial % 5]);
    const PixelRayMap map(view, screen);
    for (int rect = 0; rect < 4; ++rect) {
      std::int64_t k1a = next(view.k1_min(), view.k1_max()),
                   k1b = next(view.k1_min(), view.k1_max());
      std::int64_t k2a = next(view.k2_min(), view.k2_max()),
                   k2b = next(view.k2_min(), view.k2_max());
      if (rect == 0) k1b = k1a, k2b = k2a;  // one ray
      if (rect == 3)
        k1a = view.k1_min(), k1b = view.k1_max(), k2a = view.k2_min(), k2b = view.k2_max();
      if (k1a > k1b) std::swap(k1a, k1b);
      if (k2a > k2b) std::swap(k2a, k2b);
      for (int y = 0; y < screen.height; y += 3) {
        const auto [x0, x1] = map.pixels_near(y, RayWindow{k1a, k1b, k2a, k2b});
        ASSERT_LE(0, x0);
        ASSERT_LE(x1, screen.width);
        if (x0 >= x1) ++empty_rows;
        for (int x = 0; x < screen.width; ++x) {
          if (x >= x0 && x < x1) {
            ++kept;
            // Near the rectangle: within a ray and three pixel steps of it.
            const double k[2] = {map.k1(x, y), map.k2(x, y)};
            const double lo[2] = {static_cast<double>(k1a), static_cast<double>(k2a)};
            const double hi[2] = {static_cast<double>(k1b), static_cast<double>(k2b)};
            for (int j = 0; j < 2; ++j) {
              const double step =
                  std::fabs(j == 0 ? map.k1(1, y) - map.k1(0, y) : map.k2(1, y) - map.k2(0, y));
              const double margin = 1.0 + 3.0 * step + 1e-6;
              ASSERT_GE(k[j], lo[j] - margin) << view.describe() << " " << x << "," << y;
              ASSERT_LE(k[j], hi[j] + margin) << view.describe() << " " << x << "," << y;
            }
            continue;
          }
          ++outside;
          const auto k = nearest_ray(view, screen.pixel_center(x, y));
          const bool in = k[0] >= k1a && k[0] <= k1b && k[1] >= k2a && k[1] <= k2b;
          ASSERT_FALSE(in) << view.describe() << " width " << screen.width << " pixel " << x << ","
                           << y << " ray " << k[0] << "," << k[1] << " kept [" << x0 << ", " << x1
                           << ")";
        }
      }
    }
  }
  EXPECT_GT(outside, 100000u);
  EXPECT_GT(kept, 100000u);
  EXPECT_GT(empty_rows, 0u);
}

TEST(ImageStages, BilinearWithinTheMapMargin) {
  const Volume volume = test_volume();
  std::uint64_t pixels = 0, hit_changed = 0;
  double worst = 0;
  for (const IVec3& d : kDirections) {
    for (Projection p : {Projection::first_hit, Projection::mip, Projection::composite}) {
      const KernelInfo& kernel = find_kernel("fr_ray");
      const View view(volume.dims(), d);
      const Screen screen = make_screen(view);
      RenderParams params;
      params.projection = p;
      complete_params(params, volume);
      const KernelInput in{volume, view, screen, params};
      ImageEffects fx = default_effects(p);
      fx.warp = Warp::bilinear;
      const Frame frame = render_frame(kernel, in, {}, nullptr, fx);
      const ScreenImage want = reference_screen(kernel, in, frame, fx);
      const ScreenImage& got = frame.screen;
      for (std::size_t i = 0; i < want.hit.size(); ++i) {
        ++pixels;
        if (got.hit[i] != want.hit[i]) {
          ++hit_changed;
          continue;
        }
        const double value_diff = std::fabs(static_cast<double>(got.value[i]) - want.value[i]) /
                                  (1.0 + std::fabs(static_cast<double>(want.value[i])));
        const double depth_diff = std::fabs(static_cast<double>(got.depth[i]) - want.depth[i]);
        const double shade_diff = std::fabs(static_cast<double>(got.shade[i]) - want.shade[i]);
        worst = std::max({worst, value_diff, depth_diff, shade_diff});
        for (int a = 0; a < 3; ++a) {
          worst = std::max(worst, static_cast<double>(
                                      std::fabs(got.normal[3 * i + a] - want.normal[3 * i + a])));
        }
      }
    }
  }
  // The stepped coordinates are within 2^-30 of the reference's; a weight moves by as much, and a
  // pixel's hit changes only where its hitting weight lies within that of one half.
  EXPECT_LT(worst, 1e-5);
  EXPECT_LE(hit_changed * 10000, pixels) << hit_changed << " of " << pixels;
}

TEST(ImageStages, FrameReusedAcrossProjectionsAndStages) {
  const Volume volume = test_volume();
  const View view(volume.dims(), {3, -5, 2});
  const Screen screen = make_screen(view);
  const KernelInfo& kernel = find_kernel("fr_ray");
  Frame reused;
  for (int round = 0; round < 2; ++round) {
    for (const Case& c : nearest_cases()) {
      if (std::string(c.kernel) != "fr_ray") continue;
      for (Warp w : {Warp::nearest, Warp::bilinear}) {
        RenderParams params;
        params.projection = c.projection;
        complete_params(params, volume);
        const KernelInput in{volume, view, screen, params};
        ImageEffects fx = c.effects;
        fx.warp = w;
        render_frame(kernel, in, {}, reused, nullptr, fx);
        const Frame fresh = render_frame(kernel, in, {}, nullptr, fx);
        ASSERT_EQ(screen_difference(reused.screen, fresh.screen), "")
            << projection_name(c.projection) << " " << normal_mode_name(fx.normals) << " "
            << warp_name(w) << " " << shading_name(fx.shading);
      }
    }
  }
}

// The nearest warp writes the pixels away from the hits as misses without mapping them, and into
// the screen of the nearest warp before it only those it gathered there: a reused screen must
// come out as a fresh frame's, every bit, whatever ran in between (a small blob in a corner after
// the c60 filling the view, with nearest and bilinear warps, other projections, and normals).
TEST(ImageStages, PixelsAwayFromTheHitsAreClearedInAReusedFrame) {
  const Volume full = test_volume();
  Volume blob(full.dims(), DType::u8);
  for (std::int64_t z = 1; z < 3; ++z)
    for (std::int64_t y = 15; y < 17; ++y)
      for (std::int64_t x = 2; x < 4; ++x) blob.data<std::uint8_t>()[blob.index(x, y, z)] = 200;
  const KernelInfo& fr = find_kernel("fr_ray");
  ImageEffects plain;
  plain.normals = NormalMode::none;
  plain.shading = Shading::none;
  ImageEffects lit;
  lit.normals = NormalMode::zbuffer_central;
  lit.shading = Shading::lambert;
  ImageEffects smooth = plain;
  smooth.warp = Warp::bilinear;
  struct Step {
    bool small;  // the blob (checked against a fresh frame), else the c60
    Projection projection;
    ImageEffects effects;
  };
  const Projection first = Projection::first_hit, mip = Projection::mip;
  const Step steps[] = {{false, first, plain}, {true, first, plain},  {false, first, smooth},
                        {true, first, plain},  {false, first, plain}, {false, mip, plain},
                        {true, first, lit},    {false, first, lit},   {true, first, plain},
                        {true, first, plain},  {false, first, plain}, {true, first, lit}};
  for (const IVec3& d : kDirections) {
    const View view(full.dims(), d);
    const Screen screen = make_screen(view);
    Frame frame;
    std::size_t covered = 0;
    for (const Step& step : steps) {
      RenderParams params;
      params.projection = step.projection;
      complete_params(params, full);
      const KernelInput in{step.small ? blob : full, view, screen, params};
      render_frame(fr, in, {}, frame, nullptr, step.effects);
      if (!step.small) {
        covered = 0;
        for (std::uint8_t h : frame.screen.hit) covered += h;
        continue;
      }
      const Frame fresh = render_frame(fr, in, {}, nullptr, step.effects);
      std::size_t hits = 0;
      for (std::uint8_t h : fresh.screen.hit) hits += h;
      ASSERT_GT(covered + 1, 4 * hits + 10);  // the c60 covered far more pixels than the blob
      ASSERT_EQ(screen_difference(frame.screen, fresh.screen), "")
          << view.describe() << " normals " << normal_mode_name(step.effects.normals);
    }
  }
}

// The nearest warp without normals writes no normals over a screen whose normals it left at zero
// in the frame before: a frame that a pixel-space kernel (which writes its own normals) or a pass
// with normals shared in between must come out as a fresh frame's, every bit.
TEST(ImageStages, ZeroNormalsAreRewrittenAfterAnyPassThatSetNormals) {
  const Volume volume = test_volume();
  const View view(volume.dims(), {3, -5, 2});
  const Screen screen = make_screen(view);
  const KernelInput in{volume, view, screen, RenderParams{}};
  ImageEffects plain;  // nearest, no normals, no shading
  plain.normals = NormalMode::none;
  plain.shading = Shading::none;
  ImageEffects lit = plain;
  lit.normals = NormalMode::zbuffer_central;
  lit.shading = Shading::lambert;
  ImageEffects gradient = plain;
  gradient.normals = NormalMode::gradient;
  const KernelInfo& fr = find_kernel("fr_ray");
  const KernelInfo& dda = find_kernel("dda");
  const Frame want = render_frame(fr, in, {}, nullptr, plain);
  std::size_t nonzero = 0;
  for (float n : render_frame(fr, in, {}, nullptr, lit).screen.normal) nonzero += n != 0.0f;
  ASSERT_GT(nonzero, 0u);  // the passes in between leave normals that the plain frame must clear
  struct Step {
    const KernelInfo* kernel;
    ImageEffects effects;
  };
  Frame frame;
  for (const Step& step : {Step{&fr, plain}, Step{&fr, plain}, Step{&fr, lit}, Step{&fr, plain},
                           Step{&dda, gradient}, Step{&fr, plain}, Step{&fr, plain}}) {
    render_frame(*step.kernel, in, {}, frame, nullptr, step.effects);
    if (step.kernel != &fr || step.effects.normals != NormalMode::none) continue;
    ASSERT_EQ(screen_difference(frame.screen, want.screen), "");
  }
}

TEST(ImageStages, SteadyFrameAllocatesNothing) {
  const Volume volume = test_volume();
  const ThreadLimit limit(1);  // a worker's per-thread rows are made on its first frame
  for (const char* name : {"fr_ray", "dda"}) {
    for (Warp w : {Warp::nearest, Warp::bilinear}) {
      const KernelInfo& kernel = find_kernel(name);
      const View view(volume.dims(), {-7, 3, 11});
      const Screen screen = make_screen(view);
      const KernelInput in{volume, view, screen, RenderParams{}};
      ImageEffects fx;
      fx.warp = w;
      Frame frame;
      render_frame(kernel, in, {}, frame, nullptr, fx);
      finish_screen(kernel, in, frame, fx);
      g_allocations = 0;
      g_counting = true;
      finish_screen(kernel, in, frame, fx);
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0u) << name << " " << warp_name(w);
    }
  }
}

}  // namespace
}  // namespace drc
