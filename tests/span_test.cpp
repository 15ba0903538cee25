// The O(1) span of a ray (fr-lines.md §2 and the errata: entry = max of the two projections'
// entries, exit = min of their exits) against brute force: for each ray (k1, k2) the set
// {x in [0, X) : voxel_at(k1, k2, x) is inside the box} must be one contiguous interval and equal
// ray_span(k1, k2); rays outside the k1/k2 rectangle never meet the volume; every voxel's ray lies
// in the rectangle and each of the four rectangle bounds is reached by some voxel (tight).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "harness/core/view.hpp"
#include "tests/support/symmetries.hpp"

namespace drc {
namespace {

std::string where(const Dims& n, const IVec3& d, std::uint64_t seed) {
  return fmt::format("dir ({},{},{}) dims {}x{}x{} seed {}", d[0], d[1], d[2], n[0], n[1], n[2],
                     seed);
}

bool inside(const View& v, const IVec3& q) {
  return q[0] >= 0 && q[0] < v.X() && q[1] >= 0 && q[1] < v.Y() && q[2] >= 0 && q[2] < v.Z();
}

IVec3 random_direction(std::mt19937_64& rng, int cls) {
  static const std::int64_t scales[] = {
      1, 3, 8, 100, 4099, std::int64_t{1} << 20, std::int64_t{1} << 31};
  const std::int64_t scale = scales[rng() % 7];
  std::array<std::int64_t, 3> m{};
  for (auto& v : m) v = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(scale + 1));
  if (rng() % 5 == 0) m[rng() % 3] = 0;
  if (rng() % 7 == 0) m[rng() % 2 + 1] = m[0];  // a1 = w or a2 = w: exact diagonal projections
  std::sort(m.begin(), m.end(), std::greater<>());
  if (m[0] == 0) m[0] = 1;
  return test::place_in_class(m, cls);
}

// Checks every ray of the rectangle grown by `margin` on each side; returns the number of
// non-empty rays. Stops at the first failure (the message replays it).
std::int64_t check_spans_by_brute_force(const View& v, const std::string& ctx,
                                        std::int64_t margin) {
  std::int64_t non_empty = 0;
  for (std::int64_t k1 = v.k1_min() - margin; k1 <= v.k1_max() + margin; ++k1) {
    for (std::int64_t k2 = v.k2_min() - margin; k2 <= v.k2_max() + margin; ++k2) {
      std::int64_t first = -1, last = -1, count = 0;
      for (std::int64_t x = 0; x < v.X(); ++x) {
        if (!inside(v, v.voxel_at(k1, k2, x))) continue;
        if (first < 0) first = x;
        last = x;
        ++count;
      }
      const RaySpan s = v.ray_span(k1, k2);
      const std::string ray = fmt::format("{} ray ({},{})", ctx, k1, k2);
      if (count == 0) {
        EXPECT_TRUE(s.empty()) << ray << ": misses the box but span [" << s.entry << ", " << s.exit
                               << "]";
        if (!s.empty()) return -1;
        continue;
      }
      ++non_empty;
      const bool in_rectangle =
          k1 >= v.k1_min() && k1 <= v.k1_max() && k2 >= v.k2_min() && k2 <= v.k2_max();
      EXPECT_TRUE(in_rectangle) << ray << ": meets the box outside the k1/k2 rectangle";
      EXPECT_EQ(count, last - first + 1) << ray << ": inside set is not contiguous";
      EXPECT_EQ(s.entry, first) << ray << ": entry";
      EXPECT_EQ(s.exit, last) << ray << ": exit";
      EXPECT_EQ(s.length(), count) << ray << ": length";
      if (!in_rectangle || count != last - first + 1 || s.entry != first || s.exit != last)
        return -1;
    }
  }
  return non_empty;
}

// Every voxel's ray is in the rectangle, the voxel lies in its ray's span, and the bounds are
// reached: the spec's corner rays (0, Y-1, Z-1) -> (k1_min, k2_min), (X-1, 0, 0) -> (k1_max,
// k2_max).
void check_rectangle(const View& v, const std::string& ctx, std::int64_t crossing_rays) {
  std::int64_t lo1 = INT64_MAX, hi1 = INT64_MIN, lo2 = INT64_MAX, hi2 = INT64_MIN;
  std::vector<char> seen(static_cast<std::size_t>(v.ray_count()), 0);
  std::int64_t distinct = 0;
  for (std::int64_t x = 0; x < v.X(); ++x) {
    for (std::int64_t y = 0; y < v.Y(); ++y) {
      for (std::int64_t z = 0; z < v.Z(); ++z) {
        const auto [k1, k2] = v.ray_of({x, y, z});
        const std::string at =
            fmt::format("{} voxel q ({},{},{}) ray ({},{})", ctx, x, y, z, k1, k2);
        ASSERT_TRUE(k1 >= v.k1_min() && k1 <= v.k1_max() && k2 >= v.k2_min() && k2 <= v.k2_max())
            << at << " outside rectangle k1 [" << v.k1_min() << ", " << v.k1_max() << "] k2 ["
            << v.k2_min() << ", " << v.k2_max() << "]";
        const RaySpan s = v.ray_span(k1, k2);
        ASSERT_TRUE(s.entry <= x && x <= s.exit)
            << at << " not in span [" << s.entry << ", " << s.exit << "]";
        lo1 = std::min(lo1, k1);
        hi1 = std::max(hi1, k1);
        lo2 = std::min(lo2, k2);
        hi2 = std::max(hi2, k2);
        const auto slot =
            static_cast<std::size_t>((k1 - v.k1_min()) * v.k2_count() + (k2 - v.k2_min()));
        if (!seen[slot]) ++distinct;
        seen[slot] = 1;
      }
    }
  }
  EXPECT_EQ(lo1, v.k1_min()) << ctx << ": k1_min not tight";
  EXPECT_EQ(hi1, v.k1_max()) << ctx << ": k1_max not tight";
  EXPECT_EQ(lo2, v.k2_min()) << ctx << ": k2_min not tight";
  EXPECT_EQ(hi2, v.k2_max()) << ctx << ": k2_max not tight";
  EXPECT_EQ(distinct, crossing_rays) << ctx << ": rays with a voxel != rays with a non-empty span";
  const auto lo = v.ray_of({0, v.Y() - 1, v.Z() - 1});
  const auto hi = v.ray_of({v.X() - 1, 0, 0});
  EXPECT_EQ(lo[0], v.k1_min()) << ctx;
  EXPECT_EQ(lo[1], v.k2_min()) << ctx;
  EXPECT_EQ(hi[0], v.k1_max()) << ctx;
  EXPECT_EQ(hi[1], v.k2_max()) << ctx;
  EXPECT_FALSE(v.ray_span(lo[0], lo[1]).empty()) << ctx;
  EXPECT_FALSE(v.ray_span(hi[0], hi[1]).empty()) << ctx;
}

TEST(RaySpan, EqualsBruteForceOnRandomDirectionsAndDims) {
  constexpr std::uint64_t kSeed = 4242;
  std::mt19937_64 rng(kSeed);
  for (int iter = 0; iter < 1440; ++iter) {
    const IVec3 d = random_direction(rng, iter);
    const Dims n{1 + static_cast<std::int64_t>(rng() % 14),
                 1 + static_cast<std::int64_t>(rng() % 14),
                 1 + static_cast<std::int64_t>(rng() % 14)};
    const View v(n, d);
    const std::string ctx = where(n, d, kSeed) + fmt::format(" iter {}", iter);
    const std::int64_t crossing = check_spans_by_brute_force(v, ctx, 2);
    ASSERT_GE(crossing, 1) << ctx;
    check_rectangle(v, ctx, crossing);
    if (HasFatalFailure()) return;
  }
}

TEST(RaySpan, EqualsBruteForceOnSpecialDirectionsAndThinDims) {
  const Dims dims_list[] = {{1, 1, 1},   {1, 9, 1},   {9, 1, 1},  {1, 1, 9}, {16, 16, 1},
                            {1, 12, 12}, {12, 1, 12}, {2, 17, 3}, {23, 2, 2}};
  std::vector<IVec3> dirs;
  for (int axis = 0; axis < 3; ++axis) {
    for (std::int64_t s : {1, -1, 7, -7}) {
      IVec3 d{0, 0, 0};
      d[axis] = s;
      dirs.push_back(d);
    }
  }
  for (const IVec3& m : {IVec3{1, 1, 1}, IVec3{1, 1, 0}, IVec3{1, 0, 1}, IVec3{0, 1, 1},
                         IVec3{2, 2, 1}, IVec3{2, 1, 2}, IVec3{1, 2, 2}, IVec3{3, 0, 7},
                         IVec3{1 << 20, (1 << 20) - 1, 3}, IVec3{(1 << 20) + 1, 1, 1 << 20}}) {
    for (int sign = 0; sign < 8; ++sign) {
      IVec3 d = m;
      for (int k = 0; k < 3; ++k) {
        if ((sign >> k) & 1) d[k] = -d[k];
      }
      dirs.push_back(d);
    }
  }
  for (const Dims& n : dims_list) {
    for (const IVec3& d : dirs) {
      const View v(n, d);
      const std::string ctx = where(n, d, 0);
      const std::int64_t crossing = check_spans_by_brute_force(v, ctx, 3);
      ASSERT_GE(crossing, 1) << ctx;
      check_rectangle(v, ctx, crossing);
      if (HasFatalFailure()) return;
    }
  }
}

// Where the two projections' intervals overlap only partly, the entry is the later of the two:
// a ray that enters the y box at x = 0 but the z box only at x = 2 starts at 2 (the errata).
TEST(RaySpan, EntryIsTheMaxOfTheProjectionEntries) {
  const View v({8, 8, 8}, {4, 1, 3});  // w = 4, a1 = 1, a2 = 3, c = 2
  // Ray (0, 2): y = F1(x) = floor((x + 2) / 4) is in [0, 8) for every x in [0, 8);
  // z = F2(x) - 2 = floor((3x + 2) / 4) - 2 >= 0 from x = 2 on.
  const RaySpan s = v.ray_span(0, 2);
  EXPECT_EQ(s.entry, 2);
  EXPECT_EQ(s.exit, 7);
  // Ray (-7, 0): y = F1(x) + 7 < 8 only while F1(x) = 0, i.e. x <= 1; z = F2(x) in range for x < 8.
  const RaySpan t = v.ray_span(-7, 0);
  EXPECT_EQ(t.entry, 0);
  EXPECT_EQ(t.exit, 1);
}

}  // namespace
}  // namespace drc
