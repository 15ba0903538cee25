#include "harness/core/ray_counts.hpp"

#include <algorithm>
#include <vector>

#include "harness/core/fr_walk.hpp"

namespace drc {

K2Interval crossing_k2(const View& v, std::int64_t k1) {
  std::int64_t xa = 0, xb = v.X() - 1;
  if (v.a1() == 0) {
    const std::int64_t y = v.F1(0) - k1;
    if (y < 0 || y > v.Y() - 1) return {};
  } else {
    xa = std::max(xa, ceil_div(k1 * v.w() - v.c(), v.a1()));
    xb = std::min(xb, floor_div((k1 + v.Y()) * v.w() - v.c() - 1, v.a1()));
    if (xa > xb) return {};
  }
  return {v.F2(xa) - v.Z() + 1, v.F2(xb)};
}

std::uint64_t tile_voxels(const View& v, const Tile& tile) {
  const std::int64_t X = v.X(), Y = v.Y(), Z = v.Z(), w = v.w(), a1 = v.a1(), a2 = v.a2();
  std::int64_t F1 = 0, F2 = 0, r1 = v.c(), r2 = v.c();  // F(0) = floor(c / w) = 0, c < w
  std::uint64_t total = 0;
  for (std::int64_t x = 0; x < X; ++x) {
    if (F1 - Y + 1 >= tile.r1 || F2 - Z + 1 >= tile.c1) break;  // F1, F2 never decrease
    const std::int64_t rows = std::min(F1 + 1, tile.r1) - std::max(F1 - Y + 1, tile.r0);
    const std::int64_t cols = std::min(F2 + 1, tile.c1) - std::max(F2 - Z + 1, tile.c0);
    if (rows > 0 && cols > 0) total += static_cast<std::uint64_t>(rows * cols);
    if (fr_carry(r1, a1, w)) ++F1;
    if (fr_carry(r2, a2, w)) ++F2;
  }
  return total;
}

std::int64_t projection_exit(const View& v, std::int64_t a, std::int64_t k, std::int64_t extent) {
  if (a == 0) return v.X() - 1;  // a crossing ray is inside this projection for every x
  return std::min<std::int64_t>(v.X() - 1, floor_div((k + extent) * v.w() - v.c() - 1, a));
}

}  // namespace drc
