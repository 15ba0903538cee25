// Statistics of timing samples: what drc needs to say whether two sets of frame times
// differ, and whether one set has settled. Short and distribution-free, written here because no
// C++ statistics library fits (the formulas follow scipy.stats.mannwhitneyu and the order-statistic
// interval of the median; tests/stats_test.cpp checks them against values scipy gives).
#pragma once
#include <cstdint>
#include <vector>

namespace drc::stats {

double median(std::vector<double> v);
/// Quantile q in [0, 1] with linear interpolation between order statistics (numpy's default).
double quantile(std::vector<double> v, double q);

struct Interval {
  double lo = 0, hi = 0;
  double coverage = 0;  // the interval's real coverage (order statistics have discrete levels)
};

/// Distribution-free interval of the median from order statistics: [x_(k), x_(n+1-k)] with the
/// largest k whose coverage 1 - 2 P(Binomial(n, 1/2) < k) is at least `confidence`. Below six
/// samples no pair reaches 95 %: the interval is then [min, max] with its lower coverage.
Interval median_interval(std::vector<double> v, double confidence = 0.95);

struct MannWhitney {
  double u = 0;        // U of the first sample (scipy's statistic)
  double p = 1;        // two-sided p-value
  bool exact = false;  // exact null distribution (small samples without ties) or normal approx.
};

/// Two-sided Mann-Whitney U test as scipy.stats.mannwhitneyu(a, b) with its defaults
/// (method "auto": exact when one sample has at most 8 values and there are no ties, else the
/// normal approximation with tie correction and continuity correction). Google Benchmark's
/// compare.py uses the same test.
MannWhitney mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b);

/// Percentile bootstrap interval of median(b) / median(a): `resamples` draws of each sample with
/// replacement from a fixed seed (the same inputs always give the same interval).
Interval bootstrap_ratio_of_medians(const std::vector<double>& a, const std::vector<double>& b,
                                    double confidence = 0.95, int resamples = 2000,
                                    std::uint64_t seed = 0x5eed);

double geometric_mean(const std::vector<double>& v);

}  // namespace drc::stats
