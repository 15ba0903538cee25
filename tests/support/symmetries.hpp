// Test support: the 48 sign/axis symmetries of a direction and random directions that cover them.
// A direction's class is which axis holds the largest, the middle and the smallest magnitude (6
// orderings) times its sign pattern (8): the cases fr-lines.md §1 normalizes away, so a kernel
// that is right in one class and wrong in another shows up here.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <random>
#include <vector>

#include "harness/core/view.hpp"

namespace drc::test {

inline constexpr std::array<std::array<int, 3>, 6> kAxisOrders = {
    {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};

/// Magnitudes m (largest first) placed in the axis order and signs of class cls % 48.
inline IVec3 place_in_class(const std::array<std::int64_t, 3>& m, int cls) {
  IVec3 d{};
  for (int k = 0; k < 3; ++k) d[kAxisOrders[static_cast<std::size_t>(cls % 48 / 8)][k]] = m[k];
  for (int k = 0; k < 3; ++k) {
    if ((cls >> k) & 1) d[k] = -d[k];
  }
  return d;
}

/// The class 0..47 of d: axis order of the magnitudes (ties to the lower index) * 8 + signs.
inline int symmetry_class(const IVec3& d) {
  std::array<int, 3> order = {0, 1, 2};
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return std::llabs(d[a]) > std::llabs(d[b]); });
  const int perm = static_cast<int>(std::find(kAxisOrders.begin(), kAxisOrders.end(), order) -
                                    kAxisOrders.begin());
  const int signs = (d[0] < 0 ? 1 : 0) | (d[1] < 0 ? 2 : 0) | (d[2] < 0 ? 4 : 0);
  return perm * 8 + signs;
}

/// The class of d when its magnitudes are pairwise distinct and non-zero, else -1 (no tie rule
/// needed: the class is the only one d belongs to).
inline int strict_symmetry_class(const IVec3& d) {
  const std::array<std::int64_t, 3> m{std::llabs(d[0]), std::llabs(d[1]), std::llabs(d[2])};
  if (m[0] == 0 || m[1] == 0 || m[2] == 0 || m[0] == m[1] || m[1] == m[2] || m[0] == m[2])
    return -1;
  return symmetry_class(d);
}

/// `count` random directions, direction i in class i % 48 (distinct magnitudes, mag[1] >= 2, so a
/// signed zero turned into -1 stays the smallest), magnitudes at scales up to 2^20.
inline std::vector<IVec3> random_directions(std::size_t count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<IVec3> dirs;
  for (std::size_t i = 0; i < count; ++i) {
    const int cls = static_cast<int>(i % 48);
    const std::int64_t scales[] = {3, 20, 1000, (1 << 20) - 1};
    const std::int64_t scale = scales[rng() % 4];
    std::array<std::int64_t, 3> mag{};
    mag[0] = 3 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(scale));
    mag[1] = 2 + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(mag[0] - 2));
    mag[2] = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(mag[1]));
    IVec3 d{};
    for (int k = 0; k < 3; ++k) d[kAxisOrders[static_cast<std::size_t>(cls / 8)][k]] = mag[k];
    for (int k = 0; k < 3; ++k) {
      if ((cls >> k) & 1) d[k] = d[k] == 0 ? 0 : -d[k];
    }
    // A zero smallest component cannot carry a sign: give it magnitude 1 when a sign is asked.
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0 && ((cls >> k) & 1)) d[k] = -1;
    }
    dirs.push_back(d);
  }
  return dirs;
}

/// One random direction placed in the axis order and signs of class cls % 48, with ties, zero
/// components and magnitudes up to 2^34 on purpose (so it may fall in a neighbouring class).
inline IVec3 random_direction(std::mt19937_64& rng, int cls) {
  static const std::int64_t scales[] = {1, 4, 33, 1000, (1 << 20) - 3, std::int64_t{1} << 34};
  const std::int64_t scale = scales[rng() % 6];
  std::array<std::int64_t, 3> m{};
  for (auto& v : m) v = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(scale + 1));
  if (rng() % 6 == 0) m[rng() % 3] = 0;
  if (rng() % 6 == 0) m[1] = m[0];
  std::sort(m.begin(), m.end(), std::greater<>());
  if (m[0] == 0) m[0] = 1;
  return place_in_class(m, cls);
}

}  // namespace drc::test
