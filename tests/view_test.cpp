// View set-up against fr-lines.md §1–3, written out again here from the spec (not from view.cpp):
// major axis with ties to the lower index, Y and Z in increasing index order, signs (zero counts
// as +), w, a1, a2, c = floor(w/2), the k1/k2 rectangle, F1/F2 and naive depth with true floor,
// normalize/denormalize, and the 64-bit refusal limit max|d| * (X + 2Y + 2Z + 4) < 2^62.
#include "harness/core/view.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/symmetries.hpp"

namespace drc {
namespace {

using i128 = __int128;

// True floor of a / b for b > 0, written differently from int_math.hpp on purpose.
std::int64_t spec_floor(i128 a, i128 b) {
  i128 q = a / b;
  if (q * b > a) --q;
  return static_cast<std::int64_t>(q);
}

i128 abs128(std::int64_t v) {
  return v < 0 ? -static_cast<i128>(v) : static_cast<i128>(v);
}

// The normalized frame of fr-lines.md §1, computed from the text of the spec.
struct SpecFrame {
  int M = 0, Y = 0, Z = 0;
  std::array<int, 3> s{};
  std::int64_t w = 0, a1 = 0, a2 = 0, c = 0, X = 0, YD = 0, ZD = 0;
  std::int64_t F1(std::int64_t x) const { return spec_floor(i128{a1} * x + c, w); }
  std::int64_t F2(std::int64_t x) const { return spec_floor(i128{a2} * x + c, w); }
};

SpecFrame spec_frame(const Dims& n, const IVec3& d) {
  SpecFrame f;
  const i128 mx = std::max({abs128(d[0]), abs128(d[1]), abs128(d[2])});
  f.M = abs128(d[0]) == mx ? 0 : (abs128(d[1]) == mx ? 1 : 2);  // first index reaching the max
  std::vector<int> others;
  for (int i = 0; i < 3; ++i) {
    if (i != f.M) others.push_back(i);
  }
  f.Y = others[0];
  f.Z = others[1];
  for (int i = 0; i < 3; ++i) f.s[i] = d[i] >= 0 ? 1 : -1;
  f.w = static_cast<std::int64_t>(abs128(d[f.M]));
  f.a1 = static_cast<std::int64_t>(abs128(d[f.Y]));
  f.a2 = static_cast<std::int64_t>(abs128(d[f.Z]));
  f.c = f.w / 2;
  f.X = n[f.M];
  f.YD = n[f.Y];
  f.ZD = n[f.Z];
  return f;
}

std::string where(const Dims& n, const IVec3& d) {
  return fmt::format("dir ({},{},{}) dims {}x{}x{}", d[0], d[1], d[2], n[0], n[1], n[2]);
}

// Random direction of one of the 48 classes (6 placements of sorted magnitudes x 8 signs), with
// ties and zero components now and then, at scales from 1 to 2^30.
IVec3 random_direction(std::mt19937_64& rng, int cls) {
  static const std::int64_t scales[] = {
      2, 5, 64, 1000, std::int64_t{1} << 20, std::int64_t{1} << 30};
  const std::int64_t scale = scales[rng() % 6];
  std::array<std::int64_t, 3> m{};
  for (auto& v : m) v = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(scale + 1));
  if (rng() % 6 == 0) m[rng() % 3] = 0;
  if (rng() % 6 == 0) m[1] = m[0];  // a tie
  std::sort(m.begin(), m.end(), std::greater<>());
  if (m[0] == 0) m[0] = 1;
  return test::place_in_class(m, cls);
}

TEST(IntMath, FloorCeilModForNegatives) {
  EXPECT_EQ(floor_div(-7, 2), -4);
  EXPECT_EQ(floor_div(7, 2), 3);
  EXPECT_EQ(floor_div(-6, 2), -3);
  EXPECT_EQ(ceil_div(-7, 2), -3);
  EXPECT_EQ(ceil_div(7, 2), 4);
  EXPECT_EQ(floor_mod(-7, 3), 2);
  EXPECT_EQ(floor_mod(7, 3), 1);
  std::mt19937_64 rng(11);
  for (int i = 0; i < 20000; ++i) {
    const std::int64_t a = static_cast<std::int64_t>(rng() % 2000001) - 1000000;
    const std::int64_t b = 1 + static_cast<std::int64_t>(rng() % 1000);
    ASSERT_EQ(floor_div(a, b), spec_floor(a, b)) << a << " / " << b;
    ASSERT_EQ(ceil_div(a, b), -spec_floor(-static_cast<i128>(a), b)) << a << " / " << b;
    ASSERT_EQ(floor_mod(a, b), a - b * spec_floor(a, b)) << a << " mod " << b;
  }
}

TEST(View, RefusesZeroDirection) {
  for (const Dims& n : {Dims{4, 4, 4}, Dims{1, 1, 1}, Dims{16, 16, 1}}) {
    EXPECT_THROW(View(n, {0, 0, 0}), std::invalid_argument);
  }
  try {
    View({4, 4, 4}, {0, 0, 0});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zero"), std::string::npos) << e.what();
  }
}

TEST(View, RefusesNonPositiveDims) {
  EXPECT_THROW(View({0, 4, 4}, {1, 2, 3}), std::invalid_argument);
  EXPECT_THROW(View({4, -1, 4}, {1, 2, 3}), std::invalid_argument);
  EXPECT_THROW(View({4, 4, 0}, {1, 2, 3}), std::invalid_argument);
}

// Every parameter of the view, on random directions of all 48 classes (with ties and zeros) and
// random non-cubic dims, equals the spec's definition.
TEST(View, ParametersMatchSpecFrame) {
  std::mt19937_64 rng(20240601);
  for (int iter = 0; iter < 4800; ++iter) {
    const IVec3 d = random_direction(rng, iter);
    const Dims n{1 + static_cast<std::int64_t>(rng() % 20),
                 1 + static_cast<std::int64_t>(rng() % 20),
                 1 + static_cast<std::int64_t>(rng() % 20)};
    const View v(n, d);
    const SpecFrame f = spec_frame(n, d);
    SCOPED_TRACE(where(n, d) + fmt::format(" seed 20240601 iter {}", iter));
    ASSERT_EQ(v.major(), f.M);
    ASSERT_EQ(v.axes()[0], f.M);
    ASSERT_EQ(v.axes()[1], f.Y);
    ASSERT_EQ(v.axes()[2], f.Z);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(v.signs()[i], f.s[i]) << "axis " << i;
    ASSERT_EQ(v.w(), f.w);
    ASSERT_EQ(v.a1(), f.a1);
    ASSERT_EQ(v.a2(), f.a2);
    ASSERT_EQ(v.c(), f.c);
    ASSERT_GE(v.w(), v.a1());  // all slopes in [0, 1] in the normalized frame
    ASSERT_GE(v.w(), v.a2());
    ASSERT_EQ(v.X(), f.X);
    ASSERT_EQ(v.Y(), f.YD);
    ASSERT_EQ(v.Z(), f.ZD);
    ASSERT_EQ(v.k1_min(), f.F1(0) - (f.YD - 1));
    ASSERT_EQ(v.k1_max(), f.F1(f.X - 1));
    ASSERT_EQ(v.k2_min(), f.F2(0) - (f.ZD - 1));
    ASSERT_EQ(v.k2_max(), f.F2(f.X - 1));
    ASSERT_EQ(v.ray_count(), (v.k1_max() - v.k1_min() + 1) * (v.k2_max() - v.k2_min() + 1));
    for (std::int64_t x = -3 * f.X - 2; x <= 3 * f.X + 2; ++x) {
      ASSERT_EQ(v.F1(x), f.F1(x)) << "x " << x;
      ASSERT_EQ(v.F2(x), f.F2(x)) << "x " << x;
    }
    // normalize: q_i = p_axis or n_axis - 1 - p_axis by the sign of that axis; an involution.
    for (int t = 0; t < 8; ++t) {
      const IVec3 p{static_cast<std::int64_t>(rng() % n[0]),
                    static_cast<std::int64_t>(rng() % n[1]),
                    static_cast<std::int64_t>(rng() % n[2])};
      const IVec3 q = v.normalize(p);
      const int ax[3] = {f.M, f.Y, f.Z};
      for (int i = 0; i < 3; ++i) {
        const int a = ax[i];
        ASSERT_EQ(q[i], f.s[a] > 0 ? p[a] : n[a] - 1 - p[a]) << "component " << i;
      }
      ASSERT_EQ(v.denormalize(q), p);
      // ray_of and voxel_at are the spec's formulas and inverse to each other.
      const auto k = v.ray_of(q);
      ASSERT_EQ(k[0], f.F1(q[0]) - q[1]);
      ASSERT_EQ(k[1], f.F2(q[0]) - q[2]);
      ASSERT_EQ(v.voxel_at(k[0], k[1], q[0]), q);
    }
  }
}

TEST(View, MajorAxisTiesGoToTheLowerIndex) {
  struct Case {
    IVec3 d;
    int major;
  };
  const Case cases[] = {{{5, 5, 1}, 0},   {{1, 5, 5}, 1},   {{5, 1, 5}, 0},  {{-5, 5, 5}, 0},
                        {{3, -3, -3}, 0}, {{0, -7, 7}, 1},  {{0, 0, -1}, 2}, {{1, 1, 1}, 0},
                        {{2, -2, 1}, 0},  {{-1, 2, -2}, 1}, {{0, 4, 0}, 1},  {{4, 0, -4}, 0}};
  for (const Case& c : cases) {
    const View v({3, 4, 5}, c.d);
    EXPECT_EQ(v.major(), c.major) << where({3, 4, 5}, c.d);
    EXPECT_EQ(v.w(), std::max({std::abs(c.d[0]), std::abs(c.d[1]), std::abs(c.d[2])}));
  }
}

// A zero component has sign +1 (s_i = +1 iff d_i >= 0), also when it comes from a float -0.0.
TEST(View, ZeroAndNegativeZeroComponentsAreNotMirrored) {
  const IVec3 d = quantize_direction({-0.0, 1.0, -0.0}, 1024);
  EXPECT_EQ(d, (IVec3{0, 1024, 0}));
  const View v({3, 4, 5}, d);
  EXPECT_EQ(v.signs(), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(v.normalize({2, 3, 4}), (IVec3{3, 2, 4}));  // M = y, Y = x, Z = z: no flips
  const View neg({3, 4, 5}, {0, -1024, 0});
  EXPECT_EQ(neg.signs(), (std::array<int, 3>{1, -1, 1}));
  EXPECT_EQ(neg.normalize({2, 3, 4}), (IVec3{0, 2, 4}));
}

TEST(View, QuantizeDirectionRoundsRelativeToTheLargestComponent) {
  EXPECT_EQ(quantize_direction({0.3, -0.7, 0.1}, 1000), (IVec3{429, -1000, 143}));
  EXPECT_EQ(quantize_direction({-2.0, 1.0, 0.5}, 4), (IVec3{-4, 2, 1}));
  EXPECT_THROW(quantize_direction({0.0, 0.0, 0.0}, 1024), std::invalid_argument);
  EXPECT_THROW(quantize_direction({1.0, 0.0, 0.0}, 0), std::invalid_argument);
}

// naive_depth(q) = floor((w x + a1 y + a2 z + c) / w) with true floor, also for negative
// numerators (points of the extended rays outside the box, e.g. y < 0). In the original frame of a
// mirrored view the same depth is floor((d . p + K + c) / w) with K = sum over d_i < 0 of
// |d_i| (n_i - 1): mirroring only adds a constant to the linear form.
TEST(View, NaiveDepthIsTheSpecFormulaWithTrueFloor) {
  std::mt19937_64 rng(77);
  int negative_numerators = 0;
  for (int iter = 0; iter < 2400; ++iter) {
    const IVec3 d = random_direction(rng, iter);
    const Dims n{1 + static_cast<std::int64_t>(rng() % 12),
                 1 + static_cast<std::int64_t>(rng() % 12),
                 1 + static_cast<std::int64_t>(rng() % 12)};
    const View v(n, d);
    const SpecFrame f = spec_frame(n, d);
    SCOPED_TRACE(where(n, d) + fmt::format(" seed 77 iter {}", iter));
    for (int t = 0; t < 20; ++t) {
      const IVec3 q{static_cast<std::int64_t>(rng() % 60) - 30,
                    static_cast<std::int64_t>(rng() % 60) - 30,
                    static_cast<std::int64_t>(rng() % 60) - 30};
      const i128 num = i128{f.w} * q[0] + i128{f.a1} * q[1] + i128{f.a2} * q[2] + f.c;
      negative_numerators += num < 0 ? 1 : 0;
      ASSERT_EQ(v.naive_depth(q), spec_floor(num, f.w))
          << "q " << q[0] << "," << q[1] << "," << q[2];
    }
    i128 K = 0;
    for (int i = 0; i < 3; ++i) {
      if (d[i] < 0) K += abs128(d[i]) * (n[i] - 1);
    }
    for (int t = 0; t < 8; ++t) {
      const IVec3 p{static_cast<std::int64_t>(rng() % n[0]),
                    static_cast<std::int64_t>(rng() % n[1]),
                    static_cast<std::int64_t>(rng() % n[2])};
      const i128 dp = i128{d[0]} * p[0] + i128{d[1]} * p[1] + i128{d[2]} * p[2];
      ASSERT_EQ(v.naive_depth(v.normalize(p)), spec_floor(dp + K + f.c, f.w))
          << "p " << p[0] << "," << p[1] << "," << p[2];
    }
  }
  EXPECT_GT(negative_numerators, 1000);  // the true-floor branch was exercised
}

// --- The 64-bit refusal limit: max|d| * (X + 2Y + 2Z + 4) < 2^62 -------------------------------

constexpr std::int64_t kTwo62 = std::int64_t{1} << 62;

TEST(ViewOverflow, RefusesComponentsAtOrBeyond2To62) {
  const std::int64_t big[] = {kTwo62,
                              kTwo62 + 1,
                              std::numeric_limits<std::int64_t>::max(),
                              -kTwo62,
                              std::numeric_limits<std::int64_t>::min(),
                              -kTwo62 - 5};
  for (std::int64_t b : big) {
    for (int axis = 0; axis < 3; ++axis) {
      IVec3 d{1, -1, 1};
      d[axis] = b;
      EXPECT_THROW(View({1, 1, 1}, d), std::invalid_argument) << where({1, 1, 1}, d);
    }
  }
  // Just below 2^62 the component check passes but the product bound refuses: X + 2Y + 2Z + 4 >= 9.
  EXPECT_THROW(View({1, 1, 1}, {kTwo62 - 1, 0, 0}), std::invalid_argument);
  EXPECT_THROW(View({1, 1, 1}, {0, 0, -(kTwo62 - 1)}), std::invalid_argument);
}

TEST(ViewOverflow, RefusesLargeDirectionOnLargeDims) {
  const std::int64_t two40 = std::int64_t{1} << 40, two23 = std::int64_t{1} << 23;
  EXPECT_THROW(View({two23, two23, two23}, {two40, 3, -5}), std::invalid_argument);
  EXPECT_THROW(View({two23, 1, 1}, {-two40, 0, 0}), std::invalid_argument);  // 2^40 * 2^23 = 2^63
  EXPECT_THROW(View({1, two23, 1}, {0, two40, 1}), std::invalid_argument);
  EXPECT_THROW(View({1, 1, two23}, {2, 1, two40}), std::invalid_argument);
  // The same direction on dims that fit: 2^40 * (2^21 + 8) < 2^62.
  EXPECT_NO_THROW(View({std::int64_t{1} << 21, 1, 1}, {two40, 0, 0}));
  // A minor axis counts twice: 2^40 * (1 + 2 * 2^20 + 2 + 4) < 2^62 but 2^40 * (1 + 2^22 + 6) is
  // not.
  EXPECT_NO_THROW(View({1, std::int64_t{1} << 20, 1}, {two40, 1, 1}));
  EXPECT_THROW(View({1, std::int64_t{1} << 21, 1}, {two40, 1, 1}), std::invalid_argument);
  try {
    View({two23, two23, two23}, {two40, 3, -5});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2^62"), std::string::npos) << e.what();
  }
}

// Both sides of the limit, for several dims and each axis as the major one, with minor components
// up to w - 1: the largest accepted w is floor((2^62 - 1) / B), B = X + 2Y + 2Z + 4.
TEST(ViewOverflow, AcceptsTheEdgeJustBelowTheLimit) {
  // {4, 2, 2} with major x has B = 16: w = 2^58 makes the bound exactly 2^62, which must be
  // refused.
  const Dims dims_list[] = {{1, 1, 1},      {7, 5, 3}, {2, 30, 1},
                            {1000, 1, 999}, {4, 2, 2}, {1 << 20, 1 << 10, 3}};
  for (const Dims& n : dims_list) {
    for (int major = 0; major < 3; ++major) {
      const int y = major == 0 ? 1 : 0, z = major == 2 ? 1 : 2;
      const i128 B = i128{n[major]} + 2 * i128{n[y]} + 2 * i128{n[z]} + 4;
      const auto w_max = static_cast<std::int64_t>((i128{kTwo62} - 1) / B);
      ASSERT_LT(i128{w_max} * B, i128{kTwo62});
      ASSERT_GE(i128{w_max + 1} * B, i128{kTwo62});
      for (int sign = 0; sign < 8; ++sign) {
        IVec3 d{};
        d[major] = w_max;
        d[y] = w_max - 1;
        d[z] = w_max / 3;
        for (int k = 0; k < 3; ++k) {
          if ((sign >> k) & 1) d[k] = -d[k];
        }
        SCOPED_TRACE(where(n, d));
        ASSERT_NO_THROW(View(n, d));
        const View v(n, d);
        EXPECT_EQ(v.major(), major);
        EXPECT_EQ(v.w(), w_max);
        IVec3 over = d;
        over[major] = d[major] < 0 ? -(w_max + 1) : w_max + 1;
        EXPECT_THROW(View(n, over), std::invalid_argument) << where(n, over);
      }
    }
  }
}

// At the edge the set-up arithmetic is still exact: F1, F2, k ranges and depth agree with the
// 128-bit spec computation (UBSan in CI would flag any signed overflow on the way).
TEST(ViewOverflow, ArithmeticIsExactAtTheEdge) {
  const Dims n{7, 5, 3};
  const i128 B = 7 + 2 * 5 + 2 * 3 + 4;
  const auto w = static_cast<std::int64_t>((i128{kTwo62} - 1) / B);
  for (const IVec3& d : {IVec3{w, w - 1, 1}, IVec3{-w, w / 2 + 1, -(w - 7)}, IVec3{w, 0, -w}}) {
    const View v(n, d);
    const SpecFrame f = spec_frame(n, d);
    SCOPED_TRACE(where(n, d));
    EXPECT_EQ(v.k1_min(), f.F1(0) - (f.YD - 1));
    EXPECT_EQ(v.k1_max(), f.F1(f.X - 1));
    EXPECT_EQ(v.k2_min(), f.F2(0) - (f.ZD - 1));
    EXPECT_EQ(v.k2_max(), f.F2(f.X - 1));
    for (std::int64_t x = 0; x < f.X; ++x) {
      for (std::int64_t yy = 0; yy < f.YD; ++yy) {
        for (std::int64_t zz = 0; zz < f.ZD; ++zz) {
          const IVec3 q{x, yy, zz};
          const i128 num = i128{f.w} * x + i128{f.a1} * yy + i128{f.a2} * zz + f.c;
          ASSERT_EQ(v.naive_depth(q), spec_floor(num, f.w));
          const auto k = v.ray_of(q);
          ASSERT_EQ(k[0], f.F1(x) - yy);
          ASSERT_EQ(k[1], f.F2(x) - zz);
          const RaySpan s = v.ray_span(k[0], k[1]);
          ASSERT_LE(s.entry, x);
          ASSERT_GE(s.exit, x);
        }
      }
    }
  }
}

}  // namespace
}  // namespace drc
