// The timing statistics of harness/experiment/stats against values scipy 1.10 gives
// (scipy.stats.mannwhitneyu(a, b) with its defaults, scipy.stats.binom for the median interval).
#include "harness/experiment/stats.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace drc::stats {
namespace {

struct UCase {
  std::vector<double> a, b;
  double u, p;
  bool exact;
};

TEST(Stats, MannWhitneyMatchesScipy) {
  const std::vector<UCase> cases = {
      // exact null distribution: small, no ties
      {{1, 2, 3, 4, 5}, {6, 7, 8, 9, 10}, 0.0, 0.007936507936507936, true},
      {{1.1, 2.5, 3.3, 4.2, 5.9}, {2.0, 3.1, 4.5, 6.0, 7.7}, 8.0, 0.42063492063492064, true},
      {{0.010, 0.012, 0.011, 0.013, 0.0105, 0.0121, 0.0119},
       {0.0102, 0.0131, 0.0142, 0.0125, 0.0133},
       7.0,
       0.10606060606060606,
       true},
      {{3, 1, 2}, {1.5, 2.5, 3.5, 4.5}, 3.0, 0.4, true},
      // ties: normal approximation with tie and continuity correction
      {{1, 2, 2, 3}, {2, 4, 5}, 2.0, 0.19908985214820463, false},
      {{1, 2, 2, 3, 4, 5, 6, 7, 8, 9, 10},
       {2, 3, 3, 5, 7, 11, 12, 13, 14, 15},
       33.0,
       0.12878162657151393,
       false},
  };
  for (const UCase& c : cases) {
    const MannWhitney r = mann_whitney_u(c.a, c.b);
    EXPECT_DOUBLE_EQ(r.u, c.u);
    EXPECT_NEAR(r.p, c.p, 1e-12 + 1e-9 * c.p);
    EXPECT_EQ(r.exact, c.exact);
  }
  // Large samples (both > 8): normal approximation; np.linspace(1, 2, 12) vs (1.5, 2.5, 15).
  std::vector<double> a, b;
  for (int i = 0; i < 12; ++i) a.push_back(1 + i / 11.0);
  for (int i = 0; i < 15; ++i) b.push_back(1.5 + i / 14.0);
  const MannWhitney r = mann_whitney_u(a, b);
  EXPECT_DOUBLE_EQ(r.u, 25.5);
  EXPECT_NEAR(r.p, 0.001788007438567641, 1e-9);
  EXPECT_FALSE(r.exact);
  // Symmetric in its samples; identical samples are no evidence of a difference.
  EXPECT_NEAR(mann_whitney_u(b, a).p, r.p, 1e-15);
  EXPECT_DOUBLE_EQ(mann_whitney_u({1, 2, 3}, {1, 2, 3}).p, 1.0);
  EXPECT_THROW(mann_whitney_u({}, {1}), std::invalid_argument);
}

TEST(Stats, MedianIntervalFromOrderStatistics) {
  // n = 10: [x_(2), x_(9)], coverage 1 - 2 P(B(10, 1/2) <= 1) = 0.978515625.
  std::vector<double> v = {10, 1, 9, 2, 8, 3, 7, 4, 6, 5};
  Interval i = median_interval(v);
  EXPECT_EQ(i.lo, 2);
  EXPECT_EQ(i.hi, 9);
  EXPECT_DOUBLE_EQ(i.coverage, 0.978515625);
  // n = 20: k = 6, coverage 0.9586105346679688.
  v.clear();
  for (int x = 20; x >= 1; --x) v.push_back(x);
  i = median_interval(v);
  EXPECT_EQ(i.lo, 6);
  EXPECT_EQ(i.hi, 15);
  EXPECT_NEAR(i.coverage, 0.9586105346679688, 1e-15);
  // n = 5: no pair reaches 95 %; [min, max] at 0.9375.
  i = median_interval({5, 4, 3, 2, 1});
  EXPECT_EQ(i.lo, 1);
  EXPECT_EQ(i.hi, 5);
  EXPECT_DOUBLE_EQ(i.coverage, 0.9375);
  EXPECT_DOUBLE_EQ(median({3, 1, 2, 4}), 2.5);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4}, 0.25), 1.75);  // numpy.quantile
}

TEST(Stats, BootstrapRatioOfMedians) {
  const std::vector<double> a = {1.0, 1.01, 0.99, 1.02, 0.98, 1.0, 1.005};
  std::vector<double> b;
  for (double x : a) b.push_back(0.5 * x);
  const Interval i = bootstrap_ratio_of_medians(a, b);
  EXPECT_LE(i.lo, 0.5);
  EXPECT_GE(i.hi, 0.5);
  EXPECT_GT(i.lo, 0.47);
  EXPECT_LT(i.hi, 0.53);
  // Deterministic: same inputs, same interval.
  const Interval j = bootstrap_ratio_of_medians(a, b);
  EXPECT_EQ(i.lo, j.lo);
  EXPECT_EQ(i.hi, j.hi);
  EXPECT_NEAR(geometric_mean({1, 4}), 2.0, 1e-15);
}

}  // namespace
}  // namespace drc::stats
