// fr_slice against fr_ray, bit for bit (fr-lines.md §4: the same rays, slice by slice): the ray
// image (depth, hit_x, value) and every counter, in visit-all and first-hit modes, with the
// prepared slice layout and without it (the in-place strided path), for uint8, uint16 and float
// volumes; over > 500 random directions covering the 48 sign/axis classes (coverage asserted),
// axis directions, exact diagonals, zero components and components near 2^20; random volumes and
// built-in scenes at non-cubic dims (1x1x1, 1xNx1, thin slabs, 2^10x1x1, runs longer than 64);
// thresholds that hit everything, nothing, or something; 1 and 2 threads and several grains and
// partitioners. The shared verifier (verify_fr) checks exactly-once / front-set visits of the
// verification instantiation. The layout itself and its depth tables are checked against the
// spec's formulas directly.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "harness/core/screen.hpp"
#include "harness/core/slice_layout.hpp"
#include "harness/experiment/config.hpp"
#include "harness/render/render.hpp"
#include "harness/scenes/scene.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"
#include "tests/support/symmetries.hpp"

namespace drc {
namespace {

struct Result {
  RayImage rays;
  Counters counters;
};

enum class Prep { none, layout };

Result cast_with(const KernelInfo& kernel, const Volume& volume, const View& view,
                 const RenderParams& params, const ParallelOptions& parallel, Prep prep,
                 VisitCounts* visits = nullptr) {
  const Screen screen = make_screen(view, 4);
  std::shared_ptr<const void> prepared;
  if (prep == Prep::layout) prepared = prepare_kernel(kernel, volume, view, params);
  const KernelInput in{volume, view, screen, params, prepared.get()};
  Frame frame;
  prepare_frame(kernel, view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, in, parallel, buffers, frame.counters);
  return {frame.rays, frame.counters};
}

std::string describe(const IVec3& d, const Dims& n, const RenderParams& p, DType t) {
  return fmt::format("dir ({},{},{}) dims {}x{}x{} {} threshold {} {}", d[0], d[1], d[2], n[0],
                     n[1], n[2], dtype_name(t), p.threshold,
                     p.early_termination ? "first-hit" : "visit-all");
}

// First mismatching ray, for a replayable message.
std::string first_difference(const RayImage& a, const RayImage& b) {
  if (a.rows != b.rows || a.cols != b.cols || a.k1_min != b.k1_min || a.k2_min != b.k2_min) {
    return "ray image shapes differ";
  }
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] != b.depth[i] || a.hit_x[i] != b.hit_x[i] || a.value[i] != b.value[i]) {
      return fmt::format("ray ({},{}): fr_slice depth {} hit_x {} value {}, fr_ray {} {} {}",
                         a.k1_min + static_cast<std::int64_t>(i) / a.cols,
                         a.k2_min + static_cast<std::int64_t>(i) % a.cols, a.depth[i], a.hit_x[i],
                         a.value[i], b.depth[i], b.hit_x[i], b.value[i]);
    }
  }
  return "";
}

std::string counters_text(const Counters& c) {
  return fmt::format("rectangle {} crossing {} hit {} visits {} skipped {}", c.rays_rectangle,
                     c.rays_crossing, c.rays_hit, c.voxels_tested, c.voxels_proven_empty);
}

// The empty-space skipping switches: off, each alone, both (the default).
struct SkipMode {
  bool bbox, bricks;
  const char* name;
};
constexpr SkipMode kSkipOff{false, false, "skipping off"};
constexpr SkipMode kSkipModes[] = {
    {true, false, "bbox"}, {false, true, "bricks"}, {true, true, "bbox+bricks"}};

RenderParams with_skip(RenderParams p, const SkipMode& m) {
  p.skip_bbox = m.bbox;
  p.skip_bricks = m.bricks;
  return p;
}

// fr_slice with skipping against fr_ray (no skipping): the same ray image and ray counters, and
// tested + skipped = fr_ray's tests (skipping only replaces tests of voxels proven empty).
bool same_with_skipping(const Result& got, const Result& ref) {
  return got.rays == ref.rays && got.counters.rays_rectangle == ref.counters.rays_rectangle &&
         got.counters.rays_crossing == ref.counters.rays_crossing &&
         got.counters.rays_hit == ref.counters.rays_hit &&
         got.counters.voxels_tested + got.counters.voxels_proven_empty ==
             ref.counters.voxels_tested &&
         ref.counters.voxels_proven_empty == 0;
}

const KernelInfo& fr_ray() {
  return find_kernel("fr_ray");
}
const KernelInfo& fr_slice() {
  return find_kernel("fr_slice");
}

// fr_slice (prepared, and in place) == fr_ray in both modes; plus verify_fr on the verification
// instantiation. Returns the number of mismatches (each reported).
int compare_case(const Volume& volume, const IVec3& d, double threshold,
                 const ParallelOptions& parallel, bool with_verifier) {
  const View view(volume.dims(), d);
  int failures = 0;
  for (bool early : {false, true}) {
    RenderParams params;
    params.threshold = threshold;
    params.early_termination = early;
    const std::string where = describe(d, volume.dims(), params, volume.dtype()) +
                              fmt::format(" grain {} threads {}", parallel.grain, active_threads());
    const Result ref = cast_with(fr_ray(), volume, view, params, parallel, Prep::none);
    if (!early) {
      EXPECT_EQ(ref.counters.voxels_tested, volume.voxel_count()) << where;
    }
    // Skipping off: every counter equal, prepared and in place (no layout: nothing to skip).
    for (Prep prep : {Prep::layout, Prep::none}) {
      const char* how = prep == Prep::layout ? "prepared" : "in place";
      const Result got =
          cast_with(fr_slice(), volume, view, with_skip(params, kSkipOff), parallel, prep);
      const bool same = got.rays == ref.rays && got.counters == ref.counters;
      EXPECT_TRUE(same) << "fr_slice " << how << " != fr_ray: " << where << "\n  "
                        << first_difference(got.rays, ref.rays) << "\n  fr_slice "
                        << counters_text(got.counters) << "\n  fr_ray   "
                        << counters_text(ref.counters);
      failures += same ? 0 : 1;
    }
    if (const Result bare = cast_with(fr_slice(), volume, view, params, parallel, Prep::none);
        bare.counters != ref.counters) {
      ADD_FAILURE() << "in place, the default switches must not skip: " << where;
      ++failures;
    }
    // Skipping on: each switch alone and both; the same image, tested + skipped = fr_ray's tests.
    for (const SkipMode& mode : kSkipModes) {
      const RenderParams p = with_skip(params, mode);
      const Result got = cast_with(fr_slice(), volume, view, p, parallel, Prep::layout);
      const bool same = same_with_skipping(got, ref);
      EXPECT_TRUE(same) << "fr_slice " << mode.name << " != fr_ray: " << where << "\n  "
                        << first_difference(got.rays, ref.rays) << "\n  fr_slice "
                        << counters_text(got.counters) << "\n  fr_ray   "
                        << counters_text(ref.counters);
      failures += same ? 0 : 1;
      if (with_verifier) {
        VisitCounts visits(volume.voxel_count());
        const Result checked =
            cast_with(fr_slice(), volume, view, p, parallel, Prep::layout, &visits);
        const VisitReport report = verify_fr(volume, view, p, checked.rays, visits, "fr_slice");
        EXPECT_TRUE(report.ok()) << report.first_bad << " (" << where << ", " << mode.name << ")";
        EXPECT_TRUE(early ? report.front_set_exact : report.exactly_once)
            << where << " " << mode.name;
        EXPECT_EQ(report.skipped, checked.counters.voxels_proven_empty)
            << where << " " << mode.name;
        // The verification instantiation computes the same frame as the timed one.
        EXPECT_TRUE(checked.rays == got.rays && checked.counters == got.counters)
            << where << " " << mode.name << ": verify path " << counters_text(checked.counters)
            << " timed " << counters_text(got.counters);
        failures += report.ok() ? 0 : 1;
      }
    }
    if (with_verifier) {
      VisitCounts visits(volume.voxel_count());
      const RenderParams p = with_skip(params, kSkipOff);
      const Result checked =
          cast_with(fr_slice(), volume, view, p, parallel, Prep::layout, &visits);
      const VisitReport report = verify_fr(volume, view, p, checked.rays, visits, "fr_slice");
      EXPECT_TRUE(report.ok()) << report.first_bad << " (" << where << ")";
      EXPECT_TRUE(early ? report.front_set_exact : report.exactly_once) << where;
      EXPECT_EQ(report.skipped, 0u) << where;
      // The verification instantiation computes the same frame as the timed one.
      EXPECT_TRUE(checked.rays == ref.rays && checked.counters == ref.counters) << where;
      failures += report.ok() ? 0 : 1;
    }
  }
  return failures;
}

const std::vector<IVec3>& special_directions() {
  static const std::vector<IVec3> dirs = {
      {1, 0, 0},
      {-1, 0, 0},
      {0, 1, 0},
      {0, -1, 0},
      {0, 0, 1},
      {0, 0, -1},  // axes
      {7, 0, 0},
      {0, 0, -1 << 20},  // scaled axes
      {1, 1, 1},
      {-1, 1, -1},
      {1, -1, 1},
      {-1, -1, -1},
      {5, 5, 5},  // diagonals
      {1, 1, 0},
      {0, -1, 1},
      {-1, 0, -1},
      {3, 3, 1},
      {2, -1, 2},
      {-1, 4, 4},  // face diagonals
      {3, 0, 7},
      {0, 5, -2},
      {-9, 4, 0},  // zero components
      {1 << 20, (1 << 20) - 1, 3},
      {-(1 << 20), 1, (1 << 20) + 1},  // near 2^20
      {(1 << 20) + 7, -(1 << 19), 0},
      {999983, -1000003, 1000033},
  };
  return dirs;
}

Volume typed_copy(const Volume& u8, DType type, std::uint64_t seed) {
  Volume v(u8.dims(), type);
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < u8.voxel_count(); ++i) {
    const double x = u8.value(i);
    if (type == DType::u16) {
      v.set(i, x * 257.0 + static_cast<double>(rng() % 200));
    } else {
      // Floats: scaled to [-1, 1), with an occasional NaN (never a hit, as in fr_ray).
      v.data<float>()[i] = rng() % 97 == 0 ? std::numeric_limits<float>::quiet_NaN()
                                           : static_cast<float>((x - 128.0) / 128.0);
    }
  }
  return v;
}

TEST(FrSlice, Registered) {
  const KernelInfo& k = fr_slice();
  EXPECT_TRUE(k.integer_only);
  EXPECT_TRUE(k.exactly_once);
  EXPECT_EQ(k.space, IndexSpace::rays);
  EXPECT_NE(k.prepare, nullptr);
}

// The layout is the spec's: element (x, yr, zr) = voxel (x, Y-1-yr, Z-1-zr) of the normalized
// frame, padding zero; every class of axes and signs.
TEST(FrSlice, LayoutIsTheNormalizedFrameReversed) {
  const Dims n{5, 6, 7};
  Volume vol(n, DType::u16);
  for (std::size_t i = 0; i < vol.voxel_count(); ++i) vol.set(i, static_cast<double>(i + 1));
  std::set<int> classes;
  for (const IVec3& d : test::random_directions(48, 3)) {
    ASSERT_EQ(test::symmetry_class(d), static_cast<int>(classes.size()))
        << d[0] << "," << d[1] << "," << d[2];
    const View view(n, d);
    const SliceLayout layout(vol, view);
    classes.insert(test::symmetry_class(d));
    ASSERT_TRUE(layout.layout_matches(view, DType::u16));
    const std::uint16_t* e = layout.data<std::uint16_t>();
    const std::int64_t X = view.X(), Y = view.Y(), Z = view.Z();
    for (std::int64_t x = 0; x < X; ++x) {
      for (std::int64_t yr = 0; yr < Y; ++yr) {
        for (std::int64_t zr = 0; zr < Z; ++zr) {
          const IVec3 p = view.denormalize({x, Y - 1 - yr, Z - 1 - zr});
          ASSERT_EQ(e[(x * Y + yr) * Z + zr], vol.value(p))
              << fmt::format("dir ({},{},{}) element ({},{},{})", d[0], d[1], d[2], x, yr, zr);
        }
      }
    }
    for (std::int64_t k = 0; k < SliceLayout::kPadding; ++k) {
      EXPECT_EQ(e[static_cast<std::int64_t>(vol.voxel_count()) + k], 0);
    }
    // Another view of the same class shares the layout; a mirrored one does not.
    IVec3 mirrored = d;
    const int a = view.axes()[1];
    mirrored[a] = d[a] == 0 ? -1 : -d[a];  // flips the sign of y (zero counts as +)
    const View mirrored_view(n, mirrored);
    if (mirrored_view.axes() == view.axes()) {
      EXPECT_FALSE(layout.layout_matches(mirrored_view, DType::u16));
    }
    EXPECT_TRUE(layout.layout_matches(View(n, IVec3{2 * d[0], 2 * d[1], 2 * d[2]}), DType::u16));
    EXPECT_FALSE(layout.layout_matches(view, DType::u8));
  }
  EXPECT_EQ(classes.size(), 48u);
}

// The max grid is the exact maximum of each brick, slice, row and column of the copy (float: NaN
// ignored, an all-NaN brick is -inf), for every axis class and dims that are not brick multiples.
TEST(FrSlice, MaxGridIsTheMaximaOfTheCopy) {
  const Dims n{9, 6, 19};
  Volume u16(n, DType::u16), f32(n, DType::f32);
  std::mt19937_64 rng(8);
  for (std::size_t i = 0; i < u16.voxel_count(); ++i) {
    u16.set(i, static_cast<double>(rng() % 60000));
    f32.data<float>()[i] = rng() % 5 == 0 ? std::numeric_limits<float>::quiet_NaN()
                                          : static_cast<float>(rng() % 1000) - 500.0f;
  }
  auto check = [&](const Volume& vol, auto tag) {
    using T = decltype(tag);
    for (const IVec3& d : test::random_directions(48, 9)) {
      const View view(n, d);
      const SliceLayout layout(vol, view);
      const T* e = layout.data<T>();
      const MaxGrid<T>& g = layout.max_grid<T>();
      const std::int64_t X = layout.X(), Y = layout.Y(), Z = layout.Z();
      const T low = std::is_floating_point_v<T> ? -std::numeric_limits<T>::infinity()
                                                : std::numeric_limits<T>::lowest();
      std::vector<T> bricks(g.bricks.size(), low), slice(X, low), row(Y, low), column(Z, low);
      auto up = [](T& m, T v) {
        if (v > m) m = v;  // NaN never wins
      };
      for (std::int64_t x = 0; x < X; ++x) {
        for (std::int64_t yr = 0; yr < Y; ++yr) {
          for (std::int64_t zr = 0; zr < Z; ++zr) {
            const T v = e[(x * Y + yr) * Z + zr];
            up(bricks[static_cast<std::size_t>(
                   ((x / SliceLayout::kBrickX) * layout.bricks_y() + yr / SliceLayout::kBrickY) *
                       layout.bricks_z() +
                   zr / SliceLayout::kBrickZ)],
               v);
            up(slice[x], v);
            up(row[yr], v);
            up(column[zr], v);
          }
        }
      }
      const std::string where =
          fmt::format("{} dir ({},{},{})", dtype_name(vol.dtype()), d[0], d[1], d[2]);
      ASSERT_EQ(g.bricks.size(),
                static_cast<std::size_t>(layout.bricks_x() * layout.bricks_y() * layout.bricks_z() +
                                         SliceLayout::kGridPadding));
      for (std::size_t i = 0; i < bricks.size(); ++i)
        ASSERT_EQ(g.bricks[i], bricks[i]) << where << " brick " << i;
      for (std::int64_t x = 0; x < X; ++x) ASSERT_EQ(g.slice[x], slice[x]) << where;
      for (std::int64_t y = 0; y < Y; ++y) ASSERT_EQ(g.row[y], row[y]) << where;
      for (std::int64_t z = 0; z < Z; ++z) ASSERT_EQ(g.column[z], column[z]) << where;
    }
  };
  check(u16, std::uint16_t{});
  check(f32, float{});
}

// depth tables == naive_depth for every voxel (§3), at small and 2^20 scales, a1 = 0 and a1 = w.
TEST(FrSlice, DepthTablesAreTheNaiveDepth) {
  const Dims n{9, 11, 13};
  std::vector<IVec3> dirs = special_directions();
  for (const IVec3& d : test::random_directions(96, 5)) dirs.push_back(d);
  for (const IVec3& d : dirs) {
    const View view(n, d);
    const DepthTables t(view);
    for (std::int64_t x = 0; x < view.X(); ++x) {
      for (std::int64_t y = 0; y < view.Y(); ++y) {
        for (std::int64_t z = 0; z < view.Z(); ++z) {
          ASSERT_EQ(t.depth(x, y, z), view.naive_depth({x, y, z}))
              << fmt::format("dir ({},{},{}) voxel ({},{},{})", d[0], d[1], d[2], x, y, z);
        }
      }
    }
  }
}

// > 500 random directions (48 classes, coverage asserted) + the special ones, on random uint8
// volumes with random non-cubic dims, thresholds varied, a thread count and grain per case.
TEST(FrSlice, EqualsFrRayOverRandomDirections) {
  std::vector<IVec3> dirs = special_directions();
  const std::vector<IVec3> random = test::random_directions(528, 11);
  dirs.insert(dirs.end(), random.begin(), random.end());
  static const std::vector<Dims> special_dims = {
      {1, 1, 1},   {1, 17, 1},  {1, 1, 9},   {1024, 1, 1}, {1, 1, 1024}, {40, 40, 1},
      {1, 30, 30}, {30, 2, 30}, {7, 5, 130}, {130, 3, 7},  {3, 131, 4},  {70, 66, 2}};
  const double thresholds[] = {128, 128, 200, 129.5, 0, -3, 255, 256, 1000};
  const double fills[] = {0.0, 0.02, 0.1, 0.4, 1.0};
  const std::int64_t grains[] = {1, 2, 5, 16, 64, 1000};
  std::mt19937_64 rng(99);
  std::set<int> classes_passed;
  int failures = 0;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const Dims dims = i % 3 == 0 ? special_dims[(i / 3) % special_dims.size()]
                                 : Dims{static_cast<std::int64_t>(1 + rng() % 14),
                                        static_cast<std::int64_t>(1 + rng() % 14),
                                        static_cast<std::int64_t>(1 + rng() % 14)};
    const double fill = fills[rng() % 5];
    const double threshold = thresholds[rng() % 9];
    const Volume volume = random_volume(dims, fill, rng());
    ParallelOptions parallel;
    parallel.grain = grains[i % 6];
    const ThreadLimit limit(i % 2 == 0 ? 1 : 2);
    const int f = compare_case(volume, dirs[i], threshold, parallel, /*with_verifier=*/true);
    failures += f;
    if (f == 0 && i >= special_directions().size())
      classes_passed.insert(test::symmetry_class(dirs[i]));
    if (failures > 10) break;  // enough to debug from
  }
  EXPECT_EQ(classes_passed.size(), 48u) << "every sign/axis class must be covered and pass";
  EXPECT_GE(random.size(), 500u);
}

// Bit-for-bit equality of two ray images, doubles and floats by their bits (so -0.0 != +0.0).
template <class V>
bool same_bits(const std::vector<V>& a, const std::vector<V>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(V)) == 0);
}
bool same_ray_image_bits(const RayImage& a, const RayImage& b) {
  return a.k1_min == b.k1_min && a.k2_min == b.k2_min && a.rows == b.rows && a.cols == b.cols &&
         same_bits(a.depth, b.depth) && same_bits(a.hit_x, b.hit_x) &&
         same_bits(a.value, b.value) && same_bits(a.sum, b.sum) && same_bits(a.accum, b.accum) &&
         same_bits(a.rgba, b.rgba);
}

Result cast_projection(const KernelInfo& kernel, const Volume& volume, const View& view,
                       const RenderParams& params, const ParallelOptions& parallel, Prep prep,
                       VisitCounts* visits = nullptr) {
  const Screen screen = make_screen(view, 4);
  std::shared_ptr<const void> prepared;
  if (prep == Prep::layout) prepared = prepare_kernel(kernel, volume, view, params);
  const KernelInput in{volume, view, screen, params, prepared.get()};
  Frame frame;
  prepare_frame(kernel, in, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, visits};
  cast(kernel, in, parallel, buffers, frame.counters);
  return {frame.rays, frame.counters};
}

// Projections: fr_slice serves mip, xray (exact int64 sums, attenuated doubles) and composite (with
// and without early termination) over the same rays, bit-identical to fr_ray's ray image and
// counters, prepared and in place; > 500 random directions (48 classes) and the special ones,
// random and thin dims, uint8, uint16 and float volumes.
TEST(FrSlice, ProjectionsEqualFrRayBitForBit) {
  std::vector<IVec3> dirs = special_directions();
  const std::vector<IVec3> random = test::random_directions(528, 31);
  dirs.insert(dirs.end(), random.begin(), random.end());
  static const std::vector<Dims> special_dims = {{1, 1, 1},   {1, 13, 1}, {1, 1, 9},  {300, 2, 2},
                                                 {2, 2, 300}, {9, 70, 3}, {30, 1, 30}};
  std::mt19937_64 rng(2024);
  std::set<int> classes;
  int failures = 0;
  for (std::size_t i = 0; i < dirs.size() && failures < 10; ++i) {
    const Dims dims = i % 5 == 0 ? special_dims[(i / 5) % special_dims.size()]
                                 : Dims{static_cast<std::int64_t>(1 + rng() % 11),
                                        static_cast<std::int64_t>(1 + rng() % 11),
                                        static_cast<std::int64_t>(1 + rng() % 11)};
    Volume volume = random_volume(dims, 0.3, rng());
    if (i % 7 == 3) volume = typed_copy(volume, DType::u16, i);
    if (i % 7 == 5) {  // float without NaN: composite and sums see finite values
      Volume f(dims, DType::f32);
      for (std::size_t k = 0; k < volume.voxel_count(); ++k) {
        f.data<float>()[k] = static_cast<float>(volume.value(k) / 255.0 - 0.25);
      }
      volume = std::move(f);
    }
    const View view(dims, dirs[i]);
    if (i >= special_directions().size()) classes.insert(test::symmetry_class(dirs[i]));
    ParallelOptions parallel;
    parallel.grain = 1 + static_cast<std::int64_t>(i % 5) * 7;
    const ThreadLimit limit(i % 2 == 0 ? 1 : 2);
    const double vmax = volume.dtype() == DType::u16   ? 65535.0
                        : volume.dtype() == DType::f32 ? 1.0
                                                       : 255.0;
    for (int p = 0; p < 5; ++p) {
      RenderParams params;
      params.projection = p == 0   ? Projection::mip
                          : p <= 2 ? Projection::xray
                                   : Projection::composite;
      if (p == 2) params.attenuation = 0.03;
      if (p >= 3) params.transfer = default_transfer_function(vmax);
      if (p == 3) params.opacity_threshold = 0.6;
      if (p == 4) params.opacity_threshold = 2.0;  // never reached: every voxel composited
      const Result ref = cast_projection(fr_ray(), volume, view, params, parallel, Prep::none);
      for (Prep prep : {Prep::layout, Prep::none}) {
        VisitCounts visits(volume.voxel_count());
        const bool verify = i % 4 == 0;
        const Result got = cast_projection(fr_slice(), volume, view, params, parallel, prep,
                                           verify ? &visits : nullptr);
        const bool same = same_ray_image_bits(got.rays, ref.rays) && got.counters == ref.counters;
        EXPECT_TRUE(same) << "fr_slice " << projection_name(params.projection) << " case " << p
                          << (prep == Prep::layout ? " prepared" : " in place")
                          << " != fr_ray: " << describe(dirs[i], dims, params, volume.dtype())
                          << "\n  fr_slice " << counters_text(got.counters) << "\n  fr_ray   "
                          << counters_text(ref.counters) << "\n  "
                          << first_difference(got.rays, ref.rays);
        failures += same ? 0 : 1;
        if (verify) {  // each voxel tested at most once; mip and xray: exactly once
          std::uint64_t once = 0, more = 0;
          for (std::size_t k = 0; k < visits.size(); ++k) {
            once += visits[k] == 1 ? 1 : 0;
            more += visits[k] > 1 ? 1 : 0;
          }
          EXPECT_EQ(more, 0u);
          if (p <= 2 || p == 4) {
            EXPECT_EQ(once, volume.voxel_count());
          }
        }
      }
    }
  }
  EXPECT_EQ(classes.size(), 48u);
  EXPECT_GE(random.size(), 500u);
}

// The switches as the CLI and configs spell them, and /sweep/skip expanding fr_slice cases only.
TEST(FrSlice, SkipSwitchesParseAndExpandInConfigs) {
  RenderParams p;
  for (const char* name : {"none", "bbox", "bricks", "bbox,bricks"}) {
    parse_skip(name, p);
    EXPECT_EQ(skip_name(p), name);
  }
  parse_skip("bricks,bbox", p);
  EXPECT_TRUE(p.skip_bbox && p.skip_bricks);
  EXPECT_THROW(parse_skip("box", p), std::invalid_argument);
  const Config cfg = parse_config(nlohmann::json::parse(R"({
    "experiment": "skip_axis", "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_slice", "fr_ray"], "dims": 8, "views": [[3, 2, 1]],
              "skip": ["none", "bbox", "bricks", "bbox,bricks"]}})"));
  ASSERT_EQ(cfg.cases.size(), 5u);  // fr_slice x 4 switches, fr_ray once
  std::set<std::string> modes;
  for (const Case& c : cfg.cases) {
    if (c.kernel == "fr_slice") modes.insert(skip_name(c.params));
  }
  EXPECT_EQ(modes.size(), 4u);
  EXPECT_THROW(parse_config(nlohmann::json::parse(R"({
    "experiment": "bad", "setup": {"scenes": ["c60"]},
    "sweep": {"kernels": ["fr_slice"], "dims": 8, "views": [[1, 0, 0]], "skip": "all"}})")),
               ConfigError);
}

// uint16 and float volumes take their own SIMD compares: same equality, thresholds at the
// edges of the type (0, max, max + 1, negative, fractional) and NaN voxels.
TEST(FrSlice, EqualsFrRayForUint16AndFloat) {
  std::vector<IVec3> dirs = special_directions();
  const std::vector<IVec3> random = test::random_directions(96, 17);
  dirs.insert(dirs.end(), random.begin(), random.end());
  std::mt19937_64 rng(5);
  const double u16_thresholds[] = {128 * 257, 0, 65535, 65536, 40000.5, -1};
  const double f32_thresholds[] = {0.0,   0.5, -0.25,
                                   1e-30, 2.0, -std::numeric_limits<double>::infinity()};
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const Dims dims = i % 4 == 0 ? Dims{5, 3, 140}
                                 : Dims{static_cast<std::int64_t>(1 + rng() % 12),
                                        static_cast<std::int64_t>(1 + rng() % 12),
                                        static_cast<std::int64_t>(1 + rng() % 12)};
    const Volume base = random_volume(dims, 0.1, rng());
    ParallelOptions parallel;
    // Small grains cut runs short; grain 1000 keeps runs of 140 rays (three 64-lane chunks).
    parallel.grain = i % 2 == 0 ? 1000 : 1 + static_cast<std::int64_t>(i % 7) * 5;
    const Volume u16 = typed_copy(base, DType::u16, i);
    const Volume f32 = typed_copy(base, DType::f32, i);
    ASSERT_EQ(compare_case(u16, dirs[i], u16_thresholds[i % 6], parallel, i % 3 == 0), 0);
    ASSERT_EQ(compare_case(f32, dirs[i], f32_thresholds[i % 6], parallel, i % 3 == 0), 0);
  }
}

// Built-in scenes at non-cubic dims, large enough for many 64-lane chunks and tails.
TEST(FrSlice, EqualsFrRayOnScenes) {
  struct SceneCase {
    const char* scene;
    Dims dims;
  };
  const SceneCase scenes[] = {{"c60", {37, 23, 51}},      {"c60", {64, 48, 80}},
                              {"molecule", {50, 71, 33}}, {"spheres", {90, 40, 66}},
                              {"c60", {1, 40, 40}},       {"spheres", {70, 1, 129}}};
  std::vector<IVec3> dirs = {{1, 0, 0},  {0, -1, 0},      {0, 0, 1},
                             {1, 1, 1},  {-3, 2, 1},      {2, -7, 3},
                             {1, 3, -9}, {1000, 999, -1}, {-(1 << 20), 3, 1 << 19}};
  const std::vector<IVec3> random = test::random_directions(12, 23);
  dirs.insert(dirs.end(), random.begin(), random.end());
  const double thresholds[] = {1, 128, 200};
  int k = 0;
  for (const SceneCase& sc : scenes) {
    const Volume volume = voxelize(make_scene(sc.scene, sc.dims, 1), sc.dims);
    for (const IVec3& d : dirs) {
      ParallelOptions parallel;
      parallel.grain = k % 2 == 0 ? 16 : 7;
      const ThreadLimit limit(k % 3 == 0 ? 2 : 1);
      ASSERT_EQ(compare_case(volume, d, thresholds[k % 3], parallel, k % 4 == 0), 0) << sc.scene;
      ++k;
    }
  }
}

// The same frame for any thread count, partitioner and grain.
TEST(FrSlice, IndependentOfThreadsGrainAndPartitioner) {
  const Dims dims{48, 40, 72};
  const Volume volume = voxelize(make_scene("c60", dims, 1), dims);
  for (const IVec3& d : {IVec3{3, -1, 2}, IVec3{-1, 0, 0}, IVec3{5, 9, -11}}) {
    const View view(dims, d);
    for (bool early : {false, true}) {
      RenderParams params;
      params.threshold = 128;
      params.early_termination = early;
      const Result ref = cast_with(fr_ray(), volume, view, params, {}, Prep::none);
      // Skipping decides per voxel (bricks and box are fixed by the layout), so its counters are
      // independent of the tiling too.
      const Result skip_ref = cast_with(fr_slice(), volume, view, params, {}, Prep::layout);
      ASSERT_TRUE(same_with_skipping(skip_ref, ref)) << counters_text(skip_ref.counters);
      ASSERT_GT(skip_ref.counters.voxels_proven_empty, 0u);
      for (int threads : {1, 2}) {
        const ThreadLimit limit(threads);
        for (Partitioner part : {Partitioner::automatic, Partitioner::simple, Partitioner::fixed}) {
          for (std::int64_t grain : {1, 3, 16, 64, 1000}) {
            ParallelOptions p;
            p.grain = grain;
            p.partitioner = part;
            const Result got = cast_with(fr_slice(), volume, view, params, p, Prep::layout);
            ASSERT_TRUE(got.rays == ref.rays && got.counters == skip_ref.counters)
                << fmt::format("dir ({},{},{}) threads {} {} grain {} {}", d[0], d[1], d[2],
                               threads, partitioner_name(part), grain,
                               early ? "first-hit" : "visit-all")
                << "\n  " << first_difference(got.rays, ref.rays);
          }
        }
      }
    }
  }
}

// A tile taller than one band of done bits (2^12 words) is swept band by band; a volume past the
// prefetch threshold (8 MiB) prefetches the next slice. Neither may change a bit.
TEST(FrSlice, LongTilesAndLargeVolumes) {
  ParallelOptions one_tile;
  one_tile.grain = 1 << 20;
  const Volume tall = random_volume({3, 9000, 2}, 0.02, 77);
  for (const IVec3& d : {IVec3{1, 0, 0}, IVec3{7, 3, -1}, IVec3{-5, 5, 2}}) {
    EXPECT_EQ(compare_case(tall, d, 128, one_tile, true), 0);
  }
  const Volume wide = random_volume({2, 5, 9000}, 0.05, 78);  // rows of 9000 rays
  for (const IVec3& d : {IVec3{1, 0, 0}, IVec3{9, -2, 4}}) {
    EXPECT_EQ(compare_case(wide, d, 128, one_tile, true), 0);
  }
  const Dims dims{128, 128, 130};
  const Volume big = typed_copy(voxelize(make_scene("c60", dims, 1), dims), DType::f32, 3);
  ASSERT_GE(big.byte_size(), std::size_t{8} << 20);
  ParallelOptions parallel;
  parallel.grain = 64;
  // Background maps to -1, bonds (120) to -0.06: -0.5 finds bonds and atoms, 0.2 atoms only.
  EXPECT_EQ(compare_case(big, {0, 0, -1}, -0.5, parallel, false), 0);
  EXPECT_EQ(compare_case(big, {-9, 4, 7}, 0.2, parallel, false), 0);
}

// One layout serves every view of its class (dims, axes, signs); its depth tables are used only
// for the view they were built for. A layout of another class is refused.
TEST(FrSlice, PreparedLayoutReuseAndRefusal) {
  const Dims dims{20, 30, 25};
  const Volume volume = voxelize(make_scene("spheres", dims, 3), dims);
  const View built_for(dims, {2, -9, 4});
  const SliceLayout layout(volume, built_for);
  RenderParams params;
  params.threshold = 1;
  for (const IVec3& d : {IVec3{2, -9, 4}, IVec3{1, -5, 0}, IVec3{7, -20, 19}}) {
    const View view(dims, d);
    ASSERT_TRUE(layout.layout_matches(view, volume.dtype()));
    const Screen screen = make_screen(view, 4);
    const KernelInput in{volume, view, screen, params, &layout};
    Frame got;
    prepare_frame(fr_slice(), view, screen, got);
    FrameBuffers buffers{&got.rays, &got.screen, nullptr};
    cast(fr_slice(), in, {}, buffers, got.counters);
    const Result ref = cast_with(fr_ray(), volume, view, params, {}, Prep::none);
    EXPECT_TRUE(same_with_skipping({got.rays, got.counters}, ref)) << d[0] << d[1] << d[2];
  }
  const View other(dims, {2, 9, 4});
  const Screen screen = make_screen(other, 4);
  const KernelInput in{volume, other, screen, params, &layout};
  Frame frame;
  prepare_frame(fr_slice(), other, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, nullptr};
  EXPECT_THROW(cast(fr_slice(), in, {}, buffers, frame.counters), std::invalid_argument);
}

}  // namespace
}  // namespace drc
