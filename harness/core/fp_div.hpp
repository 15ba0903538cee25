// Division for the slab and boundary parameters of the floating-point traversals (dda, raymarch):
// t = (boundary - o) / u. A denormal (or tiny) component u makes that quotient overflow, and a
// caller that traps floating-point exceptions (tests/hard_cases_test.cpp) would die of a
// value whose only meaning is "this axis is never crossed on this ray". And the normalization of
// a replayed ray's direction (KernelInfo::trace), which must survive denormal and huge ones.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace drc {

/// IEEE num / den (den != 0), bit for bit, except that a quotient past the largest finite T comes
/// back as +-inf without raising FE_OVERFLOW. Only the last two binades before overflow take the
/// slow road: (num / 4) / den, exact scalings by a power of two, compared with max / 4.
template <class T>
T overflow_free_div(T num, T den) {
  constexpr T kMax = std::numeric_limits<T>::max();
  constexpr int kMaxExp = std::numeric_limits<T>::max_exponent;  // kMax < 2^kMaxExp
  if (num == T(0) || std::fabs(den) >= T(1)) return num / den;
  int en = 0, ed = 0;
  std::frexp(num, &en);  // |num| in [2^(en - 1), 2^en), no flags for finite non-zero input
  std::frexp(den, &ed);
  if (en - ed <= kMaxExp - 2) return num / den;  // |q| < 2^(kMaxExp - 1)
  const T inf = std::signbit(num) != std::signbit(den) ? -std::numeric_limits<T>::infinity()
                                                       : std::numeric_limits<T>::infinity();
  if (en - ed >= kMaxExp + 1) return inf;  // |q| > 2^kMaxExp
  // Here |num| >= 2^-51 (den is at least the smallest denormal), so num / 4 is exact, and
  // |q / 4| < 2^(kMaxExp - 1) cannot overflow; q rounds to inf iff q / 4 rounds past max / 4.
  const T quarter = (num * T(0.25)) / den;
  return std::fabs(quarter) > kMax / 4 ? inf : quarter * T(4);
}

/// Whether overflow_free_div is needed for every (b - o) / u with b in [-1/2, n - 1/2]: false when
/// |b - o| <= |o| + n + 1 <= |u| max / 4, so the plain division cannot overflow.
template <class T>
bool division_may_overflow(T o, T u, T n) {
  if (std::fabs(u) >= T(1)) return false;
  return !(std::fabs(o) + n + T(1) <= std::fabs(u) * (std::numeric_limits<T>::max() / 4));
}

/// `d` as a unit vector, without overflow or underflow to zero (scaled by its largest component
/// first); a direction that is unit already (to 1e-12) is returned as it is, bit for bit, so the
/// frame's View::unit_direction() replays exactly. `d` must be finite and non-zero.
inline std::array<double, 3> unit_or_normalized(const std::array<double, 3>& d) {
  const double m = std::max({std::fabs(d[0]), std::fabs(d[1]), std::fabs(d[2])});
  if (!(m > 0) || !std::isfinite(m)) return d;
  if (m >= 0.5 && m <= 1.0 &&  // then the squares neither overflow nor matter when they underflow
      std::fabs(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1.0) <= 1e-12) {
    return d;
  }
  std::array<double, 3> u{d[0] / m, d[1] / m, d[2] / m};
  const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& v : u) v /= len;
  return u;
}

}  // namespace drc
