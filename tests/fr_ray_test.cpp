// The fr_ray kernel and the FR walk against fr-lines.md §2, §3 and §6.
//
// - Exactly-once sweep: >= 2000 random directions over all 48 sign/axis classes plus axes, exact
//   diagonals, zero components and components near 2^20 on non-cubic and degenerate dims, both
//   modes, through the shared verifier (harness/verify_sweep) AND through an independent brute
//   force written here: per ray, x over ray_span, voxel_at, one count per voxel. The kernel's
//   per-voxel visit counts, counters and ray image must equal the brute force's exactly.
// - The walk: one voxel per major step, steps (+1, 0|1, 0|1) in the normalized frame and in the
//   26-neighbourhood in the original one, FrWalker == voxel_at at every step, remainders in [0, w).
// - Depth strictly increasing along every ray (by 1 to 3 per step), so the first hit front to back
//   is the minimal-depth object voxel: the brute-force first hit equals the full-scan reference.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "harness/core/fr_walk.hpp"
#include "harness/core/screen.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"
#include "harness/verify/verify_sweep.hpp"
#include "tests/support/symmetries.hpp"

namespace drc {
namespace {

std::string where(const Dims& n, const IVec3& d) {
  return fmt::format("dir ({},{},{}) dims {}x{}x{}", d[0], d[1], d[2], n[0], n[1], n[2]);
}

const KernelInfo& fr_ray() {
  return find_kernel("fr_ray");
}

// The walk tests' cases: a random direction of class `iter` (test::random_direction), then dims
// of 1..max_dim per axis, drawn in that order.
struct SmallCase {
  Dims n;
  IVec3 d;
};
SmallCase random_small_case(std::mt19937_64& rng, int iter, std::uint64_t max_dim) {
  const IVec3 d = test::random_direction(rng, iter);
  const Dims n{1 + static_cast<std::int64_t>(rng() % max_dim),
               1 + static_cast<std::int64_t>(rng() % max_dim),
               1 + static_cast<std::int64_t>(rng() % max_dim)};
  return {n, d};
}

// What the kernel produced, with per-voxel visit counts (the verification path).
struct KernelRun {
  RayImage image;
  Counters counters;
  std::vector<std::uint32_t> visits;
};

KernelRun run_kernel(const Volume& volume, const View& view, double threshold, bool early,
                     const ParallelOptions& parallel = {}) {
  const Screen screen = make_screen(view, 4);
  RenderParams params;
  params.threshold = threshold;
  params.early_termination = early;
  const KernelInput in{volume, view, screen, params};
  VisitCounts visits(volume.voxel_count());
  Frame frame;
  prepare_frame(fr_ray(), view, screen, frame);
  FrameBuffers buffers{&frame.rays, &frame.screen, &visits};
  cast(fr_ray(), in, parallel, buffers, frame.counters);
  KernelRun out{frame.rays, frame.counters, {}};
  out.visits.resize(visits.size());
  for (std::size_t i = 0; i < visits.size(); ++i) out.visits[i] = visits[i];
  return out;
}

// The independent brute-force caster: every ray of the rectangle, x from its span's entry to its
// exit (or to its first object voxel), the voxel from the closed form voxel_at.
KernelRun brute_cast(const Volume& volume, const View& view, double threshold, bool early) {
  KernelRun out;
  out.image.reset(view);
  out.visits.assign(volume.voxel_count(), 0);
  for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
    for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
      ++out.counters.rays_rectangle;
      const RaySpan span = view.ray_span(k1, k2);
      if (span.empty()) continue;
      ++out.counters.rays_crossing;
      bool hit = false;
      for (std::int64_t x = span.entry; x <= span.exit; ++x) {
        const IVec3 q = view.voxel_at(k1, k2, x);
        const IVec3 p = view.denormalize(q);
        const std::size_t i = volume.index(p);
        ++out.visits[i];
        ++out.counters.voxels_tested;
        const double value = volume.value(i);
        if (!hit && value >= threshold) {
          hit = true;
          const std::size_t slot = out.image.at(k1, k2);
          out.image.depth[slot] = static_cast<std::int32_t>(view.naive_depth(q));
          out.image.hit_x[slot] = static_cast<std::int32_t>(x);
          out.image.value[slot] = static_cast<float>(value);
          if (early) break;
        }
      }
      out.counters.rays_hit += hit ? 1 : 0;
    }
  }
  return out;
}

// First differing ray of two ray images, or "" if they are equal.
std::string first_ray_difference(const RayImage& a, const RayImage& b) {
  if (a.k1_min != b.k1_min || a.k2_min != b.k2_min || a.rows != b.rows || a.cols != b.cols) {
    return fmt::format("rectangles differ: k1_min {} vs {}, k2_min {} vs {}, {}x{} vs {}x{}",
                       a.k1_min, b.k1_min, a.k2_min, b.k2_min, a.rows, a.cols, b.rows, b.cols);
  }
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] != b.depth[i] || a.hit_x[i] != b.hit_x[i] || a.value[i] != b.value[i]) {
      return fmt::format("ray ({},{}): depth {} vs {}, hit_x {} vs {}, value {} vs {}",
                         a.k1_min + static_cast<std::int64_t>(i) / a.cols,
                         a.k2_min + static_cast<std::int64_t>(i) % a.cols, a.depth[i], b.depth[i],
                         a.hit_x[i], b.hit_x[i], a.value[i], b.value[i]);
    }
  }
  return "";
}

// Kernel vs brute force, both modes; the brute force itself must show exactly-once in visit-all
// mode. Returns false (after reporting) on the first difference.
bool check_against_brute_force(const Volume& volume, const View& view, double threshold,
                               const std::string& ctx) {
  const RayImage reference = reference_ray_image(volume, view, threshold);
  for (bool early : {false, true}) {
    const std::string at = ctx + (early ? " first-hit" : " visit-all");
    const KernelRun brute = brute_cast(volume, view, threshold, early);
    const KernelRun got = run_kernel(volume, view, threshold, early);
    // §3: the first object voxel front to back is the minimal-depth one (full scan).
    const std::string ref_diff = first_ray_difference(brute.image, reference);
    EXPECT_EQ(ref_diff, "") << at << ": brute-force first hit vs full-scan minimal depth";
    const std::string diff = first_ray_difference(got.image, brute.image);
    EXPECT_EQ(diff, "") << at << ": kernel vs brute force";
    EXPECT_EQ(got.counters.rays_rectangle, brute.counters.rays_rectangle) << at;
    EXPECT_EQ(got.counters.rays_crossing, brute.counters.rays_crossing) << at;
    EXPECT_EQ(got.counters.rays_hit, brute.counters.rays_hit) << at;
    EXPECT_EQ(got.counters.voxels_tested, brute.counters.voxels_tested) << at;
    EXPECT_EQ(brute.counters.rays_rectangle, static_cast<std::uint64_t>(view.ray_count())) << at;
    if (!early) {
      EXPECT_EQ(got.counters.voxels_tested, volume.voxel_count()) << at << ": voxels_tested";
    }
    if (!ref_diff.empty() || !diff.empty() || !(got.counters == brute.counters)) return false;
    const Dims& n = volume.dims();
    for (std::int64_t p2 = 0; p2 < n[2]; ++p2) {
      for (std::int64_t p1 = 0; p1 < n[1]; ++p1) {
        for (std::int64_t p0 = 0; p0 < n[0]; ++p0) {
          const std::size_t i = volume.index(p0, p1, p2);
          const auto k = view.ray_of(view.normalize({p0, p1, p2}));
          const std::string vox =
              fmt::format("{} voxel ({},{},{}) ray ({},{})", at, p0, p1, p2, k[0], k[1]);
          if (!early && brute.visits[i] != 1) {
            ADD_FAILURE() << vox << ": brute force visits it " << brute.visits[i] << " times";
            return false;
          }
          if (early && brute.visits[i] > 1) {
            ADD_FAILURE() << vox << ": brute force visits it " << brute.visits[i] << " times";
            return false;
          }
          if (got.visits[i] != brute.visits[i]) {
            ADD_FAILURE() << vox << ": kernel visits it " << got.visits[i] << " times, expected "
                          << brute.visits[i];
            return false;
          }
        }
      }
    }
  }
  return true;
}

// The special directions of the brief, each with all its sign variants and placements.
std::vector<IVec3> special_directions() {
  std::vector<IVec3> magnitudes = {{1, 0, 0},
                                   {0, 1, 0},
                                   {0, 0, 1},
                                   {6, 0, 0},
                                   {0, 0, 11},
                                   {1, 1, 1},
                                   {1, 1, 0},
                                   {1, 0, 1},
                                   {0, 1, 1},
                                   {2, 2, 1},
                                   {2, 1, 2},
                                   {1, 2, 2},
                                   {3, 0, 7},
                                   {0, 5, 5},
                                   {9, 4, 0},
                                   {1 << 20, (1 << 20) - 1, 3},
                                   {1, 1 << 20, (1 << 20) + 1},
                                   {(1 << 20) + 7, 0, 1 << 19},
                                   {(1 << 20) - 1, (1 << 20) - 1, (1 << 20) - 1}};
  std::vector<IVec3> dirs;
  for (const IVec3& m : magnitudes) {
    for (int sign = 0; sign < 8; ++sign) {
      IVec3 d = m;
      bool duplicate = false;
      for (int k = 0; k < 3; ++k) {
        if ((sign >> k) & 1) {
          if (d[k] == 0) duplicate = true;  // -0 is 0: that variant is already there
          d[k] = -d[k];
        }
      }
      if (!duplicate) dirs.push_back(d);
    }
  }
  return dirs;
}

const std::vector<Dims>& special_dims() {
  static const std::vector<Dims> dims = {{1, 1, 1},   {1, 7, 1},   {7, 1, 1},
                                         {1, 1, 7},   {16, 16, 1}, {1, 12, 12},
                                         {12, 1, 12}, {5, 9, 13},  {13, 2, 1}};
  return dims;
}

constexpr std::uint64_t kSweepSeed = 2024;

TEST(ExactlyOnceSweep, CasesCoverAll48ClassesAndTheSpecialDims) {
  const std::vector<VerifyCase> cases = verify_cases(2000, kSweepSeed);
  ASSERT_GE(cases.size(), 2000u);
  std::array<int, 48> per_class{};
  for (const VerifyCase& c : cases) {
    const int cls = test::strict_symmetry_class(c.direction);
    if (cls >= 0) ++per_class[static_cast<std::size_t>(cls)];
  }
  for (int cls = 0; cls < 48; ++cls) {
    EXPECT_GE(per_class[static_cast<std::size_t>(cls)], 10)
        << "class " << cls << " (placement " << cls / 8 << ", signs " << (cls % 8)
        << ") is barely covered by verify_cases(2000, " << kSweepSeed << ")";
  }
  for (const Dims& n :
       {Dims{1, 1, 1}, Dims{1, 7, 1}, Dims{6, 1, 1}, Dims{16, 16, 1}, Dims{1, 12, 12}}) {
    const bool present =
        std::any_of(cases.begin(), cases.end(), [&](const VerifyCase& c) { return c.dims == n; });
    EXPECT_TRUE(present) << "verify_cases lacks dims " << n[0] << "x" << n[1] << "x" << n[2];
  }
  const bool near_2_20 = std::any_of(cases.begin(), cases.end(), [](const VerifyCase& c) {
    return std::max({std::abs(c.direction[0]), std::abs(c.direction[1]),
                     std::abs(c.direction[2])}) >= (1 << 20);
  });
  EXPECT_TRUE(near_2_20);
}

TEST(ExactlyOnceSweep, SharedVerifierPassesOnRandomAndSpecialCases) {
  std::vector<VerifyCase> cases = verify_cases(2000, kSweepSeed);
  std::mt19937_64 rng(kSweepSeed);
  const double fills[] = {0.0, 0.05, 0.3, 1.0};
  std::size_t i = 0;
  for (const IVec3& d : special_directions()) {
    for (const Dims& n : special_dims()) {
      cases.push_back({d, n, fills[i++ % 4], 128.0 + static_cast<double>(rng() % 3) * 40, rng()});
    }
  }
  ParallelOptions parallel;
  parallel.grain = 3;
  const VerifySweepResult r = run_verify_sweep({&fr_ray()}, cases, parallel);
  EXPECT_EQ(r.cases, cases.size());
  EXPECT_EQ(r.checks, 2 * cases.size());
  EXPECT_EQ(r.failures, 0u);
  for (const std::string& m : r.failure_messages) ADD_FAILURE() << m;
}

TEST(ExactlyOnceSweep, KernelEqualsIndependentBruteForceOnRandomCases) {
  const std::vector<VerifyCase> cases = verify_cases(2000, kSweepSeed);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const VerifyCase& c = cases[i];
    const Volume volume = random_volume(c.dims, c.fill, c.seed);
    const View view(c.dims, c.direction);
    const std::string ctx = fmt::format(
        "case {} of verify_cases(2000, {}): {} fill {} threshold {} "
        "volume seed {}",
        i, kSweepSeed, where(c.dims, c.direction), c.fill, c.threshold, c.seed);
    if (!check_against_brute_force(volume, view, c.threshold, ctx)) return;
  }
}

TEST(ExactlyOnceSweep, KernelEqualsIndependentBruteForceOnSpecialCases) {
  std::mt19937_64 rng(99);
  const double fills[] = {0.0, 0.05, 0.3, 1.0};
  std::size_t i = 0;
  for (const IVec3& d : special_directions()) {
    for (const Dims& n : special_dims()) {
      const double fill = fills[i++ % 4];
      const std::uint64_t seed = rng();
      const Volume volume = random_volume(n, fill, seed);
      const View view(n, d);
      const std::string ctx = fmt::format("{} fill {} volume seed {}", where(n, d), fill, seed);
      if (!check_against_brute_force(volume, view, 128.0, ctx)) return;
    }
  }
}

// Exactly once still holds at the largest accepted direction (max|d| * (X + 2Y + 2Z + 4) just
// below 2^62): the 64-bit set-up and the walk's remainders do not overflow.
TEST(ExactlyOnceSweep, HoldsAtTheOverflowEdge) {
  for (const Dims& n : {Dims{7, 5, 3}, Dims{1, 1, 1}, Dims{3, 16, 16}, Dims{1, 12, 12}}) {
    const __int128 B = __int128{n[2]} + 2 * __int128{n[0]} + 2 * __int128{n[1]} + 4;  // major z
    const auto w = static_cast<std::int64_t>(((__int128{1} << 62) - 1) / B);
    for (const IVec3& d : {IVec3{w - 1, -(w / 3), w}, IVec3{-(w - 1), w - 1, -w}, IVec3{1, 0, w}}) {
      const View view(n, d);
      ASSERT_EQ(view.major(), 2);
      const Volume volume = random_volume(n, 0.2, 5);
      if (!check_against_brute_force(volume, view, 128.0, where(n, d) + " volume seed 5")) return;
    }
  }
}

// --- The walk ----------------------------------------------------------------------------------

TEST(FrWalk, OneVoxelPerMajorStepAnd26Connected) {
  constexpr std::uint64_t kSeed = 31337;
  std::mt19937_64 rng(kSeed);
  for (int iter = 0; iter < 960; ++iter) {
    const auto [n, d] = random_small_case(rng, iter, 15);
    const View view(n, d);
    const std::string ctx = where(n, d) + fmt::format(" seed {} iter {}", kSeed, iter);
    for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
      for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
        const RaySpan span = view.ray_span(k1, k2);
        if (span.empty()) continue;
        const std::string ray = fmt::format("{} ray ({},{})", ctx, k1, k2);
        FrWalker walk(view, k1, k2, span.entry);
        IVec3 prev_q{}, prev_p{};
        for (std::int64_t x = span.entry;; ++x) {
          const IVec3 q = view.voxel_at(k1, k2, x);
          const IVec3 p = view.denormalize(q);
          ASSERT_EQ(walk.x, q[0]) << ray << " x " << x;
          ASSERT_EQ(walk.y, q[1]) << ray << " x " << x;
          ASSERT_EQ(walk.z, q[2]) << ray << " x " << x;
          ASSERT_TRUE(walk.r1 >= 0 && walk.r1 < view.w()) << ray << " x " << x << " r1 " << walk.r1;
          ASSERT_TRUE(walk.r2 >= 0 && walk.r2 < view.w()) << ray << " x " << x << " r2 " << walk.r2;
          // r = (a x + c) mod w, the spec's remainder, computed in 128 bits.
          const __int128 n1 = __int128{view.a1()} * x + view.c(),
                         n2 = __int128{view.a2()} * x + view.c();
          ASSERT_EQ(walk.r1, static_cast<std::int64_t>(n1 % view.w())) << ray << " x " << x;
          ASSERT_EQ(walk.r2, static_cast<std::int64_t>(n2 % view.w())) << ray << " x " << x;
          ASSERT_EQ(walk.index, static_cast<std::int64_t>(p[0] + n[0] * (p[1] + n[1] * p[2])))
              << ray << " x " << x;
          ASSERT_EQ(walk.depth(view.c()), view.naive_depth(q)) << ray << " x " << x;
          if (x > span.entry) {
            // Normalized frame: exactly +1 along x, 0 or +1 along y and z.
            ASSERT_EQ(q[0] - prev_q[0], 1) << ray << " x " << x;
            ASSERT_TRUE(q[1] - prev_q[1] == 0 || q[1] - prev_q[1] == 1) << ray << " x " << x;
            ASSERT_TRUE(q[2] - prev_q[2] == 0 || q[2] - prev_q[2] == 1) << ray << " x " << x;
            // Original frame: a 26-neighbour, moving by exactly one along the major axis, and in
            // the direction of travel on every axis it moves along.
            for (int a = 0; a < 3; ++a) {
              const std::int64_t dp = p[a] - prev_p[a];
              ASSERT_TRUE(dp >= -1 && dp <= 1) << ray << " x " << x << " axis " << a;
              if (dp != 0) {
                ASSERT_EQ(dp > 0, d[a] > 0) << ray << " x " << x << " axis " << a;
              }
              if (a == view.major()) {
                ASSERT_NE(dp, 0) << ray << " x " << x;
              }
            }
          }
          prev_q = q;
          prev_p = p;
          if (x == span.exit) break;
          walk.step();
        }
        ASSERT_EQ(walk.x, span.exit) << ray;
      }
    }
  }
}

// fr_ray's division-free set-up: WalkTables give every ray the span of View::ray_span (a row's
// y interval with a column's z interval) and a walker equal, field by field, to the one the view
// constructs; a table built for one view does not match another.
TEST(FrWalk, TablesGiveTheViewsSpanAndWalker) {
  constexpr std::uint64_t kSeed = 4242;
  std::mt19937_64 rng(kSeed);
  WalkTables tables;
  for (int iter = 0; iter < 960; ++iter) {
    const auto [n, d] = random_small_case(rng, iter, 15);
    const View view(n, d);
    const std::string ctx = where(n, d) + fmt::format(" seed {} iter {}", kSeed, iter);
    if (!tables.matches(view)) tables.build(view);
    ASSERT_TRUE(tables.matches(view)) << ctx;
    for (std::int64_t k1 = view.k1_min() - 1; k1 <= view.k1_max() + 1; ++k1) {
      const XInterval row = tables.row_interval(k1);
      for (std::int64_t k2 = view.k2_min() - 1; k2 <= view.k2_max() + 1; ++k2) {
        const std::string ray = fmt::format("{} ray ({},{})", ctx, k1, k2);
        const XInterval col = tables.column_interval(k2);
        const RaySpan span = view.ray_span(k1, k2);
        const RaySpan from_tables{std::max(row.first, col.first), std::min(row.last, col.last)};
        ASSERT_EQ(from_tables.empty(), span.empty()) << ray;
        if (span.empty()) continue;
        ASSERT_EQ(from_tables.entry, span.entry) << ray;
        ASSERT_EQ(from_tables.exit, span.exit) << ray;
        for (const std::int64_t x0 : {span.entry, (span.entry + span.exit) / 2, span.exit}) {
          const FrWalker a(view, k1, k2, x0), b(tables, k1, k2, x0);
          ASSERT_EQ(std::tie(a.x, a.y, a.z, a.r1, a.r2, a.a1, a.a2, a.w, a.index, a.dx, a.dy, a.dz),
                    std::tie(b.x, b.y, b.z, b.r1, b.r2, b.a1, b.a2, b.w, b.index, b.dx, b.dy, b.dz))
              << ray << " x0 " << x0;
        }
      }
    }
  }
  // Same dims and line, mirrored: the addressing differs, so the tables must be rebuilt.
  const View v(Dims{5, 6, 7}, IVec3{7, 3, 2}), mirrored(Dims{5, 6, 7}, IVec3{-7, 3, 2});
  tables.build(v);
  EXPECT_TRUE(tables.matches(v));
  EXPECT_FALSE(tables.matches(mirrored));
  EXPECT_FALSE(tables.matches(View(Dims{5, 6, 7}, IVec3{7, 3, 1})));
}

// Depth along any ray, also extended beyond the box: each step adds w + a1*dy + a2*dz in [w, 3w]
// to the numerator, so the depth grows by 1, 2 or 3 (strictly increasing, fr-lines.md §3).
TEST(FrWalk, DepthStrictlyIncreasesAlongEveryRay) {
  constexpr std::uint64_t kSeed = 8080;
  std::mt19937_64 rng(kSeed);
  std::array<std::uint64_t, 4> increments{};
  for (int iter = 0; iter < 960; ++iter) {
    const auto [n, d] = random_small_case(rng, iter, 12);
    const View view(n, d);
    const std::string ctx = where(n, d) + fmt::format(" seed {} iter {}", kSeed, iter);
    for (std::int64_t k1 = view.k1_min(); k1 <= view.k1_max(); ++k1) {
      for (std::int64_t k2 = view.k2_min(); k2 <= view.k2_max(); ++k2) {
        std::int64_t prev = view.naive_depth(view.voxel_at(k1, k2, -view.X() - 2));
        for (std::int64_t x = -view.X() - 1; x <= 2 * view.X() + 2; ++x) {
          const std::int64_t depth = view.naive_depth(view.voxel_at(k1, k2, x));
          const std::int64_t inc = depth - prev;
          ASSERT_TRUE(inc >= 1 && inc <= 3) << ctx << " ray (" << k1 << "," << k2 << ") x " << x
                                            << ": depth " << prev << " -> " << depth;
          ++increments[static_cast<std::size_t>(inc)];
          prev = depth;
        }
      }
    }
  }
  EXPECT_GT(increments[1], 0u);
  EXPECT_GT(increments[2], 0u);
  EXPECT_GT(increments[3], 0u);
}

}  // namespace
}  // namespace drc
