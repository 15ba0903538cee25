#include "harness/experiment/stats.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace drc::stats {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (pos - static_cast<double>(i)) * (v[i + 1] - v[i]);
}

Interval median_interval(std::vector<double> v, double confidence) {
  Interval out;
  if (v.empty()) return out;
  std::sort(v.begin(), v.end());
  const int n = static_cast<int>(v.size());
  // pmf[i] = P(Binomial(n, 1/2) = i).
  std::vector<double> pmf(static_cast<std::size_t>(n) + 1);
  double c = std::pow(0.5, n);
  for (int i = 0; i <= n; ++i) {
    pmf[static_cast<std::size_t>(i)] = c;
    c = c * (n - i) / (i + 1);
  }
  // k (1-based): [x_(k), x_(n+1-k)] misses the median with probability 2 P(B <= k - 1).
  int best = 1;
  double best_coverage = 1 - 2 * pmf[0];
  double below = 0;
  for (int k = 1; 2 * k <= n + 1; ++k) {
    below += pmf[static_cast<std::size_t>(k - 1)];
    if (1 - 2 * below < confidence) break;
    best = k;
    best_coverage = 1 - 2 * below;
  }
  out.lo = v[static_cast<std::size_t>(best - 1)];
  out.hi = v[static_cast<std::size_t>(n - best)];
  out.coverage = std::max(0.0, best_coverage);
  return out;
}

namespace {

// Mid-ranks of the pooled sample (1-based) and the tie term sum(t^3 - t).
void ranks_of(const std::vector<double>& pooled, std::vector<double>& rank, double& tie_term) {
  const std::size_t n = pooled.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t x, std::size_t y) { return pooled[x] < pooled[y]; });
  rank.assign(n, 0);
  tie_term = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && pooled[order[j + 1]] == pooled[order[i]]) ++j;
    const double mid = 0.5 * static_cast<double>(i + j) + 1;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = mid;
    const double t = static_cast<double>(j - i + 1);
    tie_term += t * t * t - t;
    i = j + 1;
  }
}

// P(U >= u) under the null for sample sizes m, n: the number of m-subsets of {0..m+n-1} whose
// element sum minus m(m-1)/2 is k, counted by a dynamic programme over the elements.
double exact_sf(std::int64_t u, int m, int n) {
  const int mn = m * n;
  // count[j][k]: j elements chosen so far with U-contribution k.
  std::vector<std::vector<double>> count(static_cast<std::size_t>(m) + 1,
                                         std::vector<double>(static_cast<std::size_t>(mn) + 1, 0));
  count[0][0] = 1;
  for (int item = 0; item < m + n; ++item) {
    for (int j = std::min(m, item + 1); j >= 1; --j) {
      // Choosing `item` as the j-th smallest adds (item - (j - 1)) to U.
      const int add = item - (j - 1);
      if (add < 0 || add > n) continue;
      auto& dst = count[static_cast<std::size_t>(j)];
      const auto& src = count[static_cast<std::size_t>(j - 1)];
      for (int k = mn; k >= add; --k)
        dst[static_cast<std::size_t>(k)] += src[static_cast<std::size_t>(k - add)];
    }
  }
  double total = 0, tail = 0;
  for (int k = 0; k <= mn; ++k) {
    const double c = count[static_cast<std::size_t>(m)][static_cast<std::size_t>(k)];
    total += c;
    if (k >= u) tail += c;
  }
  return tail / total;
}

}  // namespace

MannWhitney mann_whitney_u(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty())
    throw std::invalid_argument("Mann-Whitney U needs two non-empty samples");
  const std::size_t n1 = a.size(), n2 = b.size();
  std::vector<double> pooled = a;
  pooled.insert(pooled.end(), b.begin(), b.end());
  std::vector<double> rank;
  double tie_term = 0;
  ranks_of(pooled, rank, tie_term);
  double r1 = 0;
  for (std::size_t i = 0; i < n1; ++i) r1 += rank[i];
  const double d1 = static_cast<double>(n1), d2 = static_cast<double>(n2);
  MannWhitney out;
  out.u = r1 - d1 * (d1 + 1) / 2;
  const double u = std::max(out.u, d1 * d2 - out.u);
  const bool small = n1 <= 8 || n2 <= 8;
  if (small && tie_term == 0 && n1 * n2 <= 200000) {
    out.exact = true;
    out.p = 2 * exact_sf(static_cast<std::int64_t>(std::llround(u)), static_cast<int>(n1),
                         static_cast<int>(n2));
  } else {
    const double n = d1 + d2;
    const double s = std::sqrt(d1 * d2 / 12 * ((n + 1) - tie_term / (n * (n - 1))));
    const double z = s > 0 ? (u - d1 * d2 / 2 - 0.5) / s : 0;
    out.p = std::erfc(z / std::sqrt(2.0));  // 2 * (1 - Phi(z))
  }
  out.p = std::clamp(out.p, 0.0, 1.0);
  return out;
}

Interval bootstrap_ratio_of_medians(const std::vector<double>& a, const std::vector<double>& b,
                                    double confidence, int resamples, std::uint64_t seed) {
  Interval out;
  if (a.empty() || b.empty()) return out;
  std::mt19937_64 rng(seed);
  std::vector<double> ratios, ra(a.size()), rb(b.size());
  ratios.reserve(static_cast<std::size_t>(resamples));
  std::uniform_int_distribution<std::size_t> pick_a(0, a.size() - 1), pick_b(0, b.size() - 1);
  for (int r = 0; r < resamples; ++r) {
    for (auto& x : ra) x = a[pick_a(rng)];
    for (auto& x : rb) x = b[pick_b(rng)];
    const double ma = median(ra);
    if (ma > 0) ratios.push_back(median(rb) / ma);
  }
  const double tail = (1 - confidence) / 2;
  out.lo = quantile(ratios, tail);
  out.hi = quantile(ratios, 1 - tail);
  out.coverage = confidence;
  return out;
}

double geometric_mean(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += std::log(x);
  return std::exp(s / static_cast<double>(v.size()));
}

}  // namespace drc::stats
