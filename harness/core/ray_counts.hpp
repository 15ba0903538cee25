// Closed forms of the counters of fr-lines.md §6 over a tile of FR rays, from the O(1) spans of §2:
// which rays of a row cross the volume, how many voxels the rays of a tile hold, and where a ray
// leaves the volume (what lies behind a hit). Kernels that decide many voxels per instruction
// (word-wise ANDs, skipped bricks) count what they decided this way instead of voxel by voxel.
#pragma once
#include <cstdint>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/core/view.hpp"

namespace drc {

/// The rays (k1, k2) of row k1 that cross the volume: k2 in [lo, hi] (empty: lo > hi). The y
/// projection keeps x in [xa, xb] (§2); there F2 climbs by steps of 0 or 1, so the k2 whose z is
/// inside for some such x form the one interval [F2(xa) - Z + 1, F2(xb)].
struct K2Interval {
  std::int64_t lo = 0, hi = -1;
  bool empty() const { return lo > hi; }
};
K2Interval crossing_k2(const View& v, std::int64_t k1);

/// Voxels of the volume whose ray lies in the tile, i.e. what the tile's rays hold in visit-all
/// mode: slice x puts the window [F1(x) - Y + 1, F1(x)] x [F2(x) - Z + 1, F2(x)] of the ray image
/// on the volume (fr-lines.md §4), so this is the sum over x of the window's overlap with the
/// tile, O(X) with the incremental F1, F2.
std::uint64_t tile_voxels(const View& v, const Tile& tile);

/// The last x of ray (k1, k2) in the volume given that it crosses it: min(X - 1, exit of the y
/// projection, exit of the z projection) (§2), split into a part per k1 and a part per k2.
std::int64_t projection_exit(const View& v, std::int64_t a, std::int64_t k, std::int64_t extent);

}  // namespace drc
