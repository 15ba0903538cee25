// The incremental walk of one FR ray (fr-lines.md §2, the paper's Algorithm 1 cleaned): from the
// entry x0, remainders r1 = (a1*x0 + c) mod w and r2 likewise; each step x += 1, r += a, and on
// r >= w: r -= w and y (or z) += 1. Integer adds and compares only. The walker also carries the
// voxel's linear index in the original volume, so mirrored axes cost nothing in the loop.
#pragma once
#include <cstddef>
#include <cstdint>

#include "harness/core/view.hpp"
#include "harness/core/volume.hpp"

namespace drc {

/// One FR step of a remainder (fr-lines.md §2): r += a, and on r >= w, r -= w. Returns whether it
/// carried, i.e. whether the minor coordinate moves by one. Every FR traversal steps through this.
inline bool fr_carry(std::int64_t& r, std::int64_t a, std::int64_t w) {
  r += a;
  if (r < w) return false;
  r -= w;
  return true;
}

struct FrWalker {
  std::int64_t x, y, z;  // normalized coordinates of the current voxel
  std::int64_t r1, r2;   // remainders in [0, w)
  std::int64_t a1, a2, w;
  std::int64_t index;       // linear index of the current voxel in the original volume
  std::int64_t dx, dy, dz;  // index steps for x+1, y+1, z+1 (signed by the mirror)

  FrWalker(const View& v, std::int64_t k1, std::int64_t k2, std::int64_t x0) {
    a1 = v.a1();
    a2 = v.a2();
    w = v.w();
    x = x0;
    r1 = floor_mod(a1 * x0 + v.c(), w);
    r2 = floor_mod(a2 * x0 + v.c(), w);
    y = v.F1(x0) - k1;
    z = v.F2(x0) - k2;
    const Dims& n = v.dims();
    const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
    const auto& ax = v.axes();
    const auto& sg = v.signs();
    dx = sg[ax[0]] * stride[ax[0]];
    dy = sg[ax[1]] * stride[ax[1]];
    dz = sg[ax[2]] * stride[ax[2]];
    const IVec3 p = v.denormalize({x, y, z});
    index = p[0] + n[0] * (p[1] + n[1] * p[2]);
  }

  void step() {
    ++x;
    index += dx;
    if (fr_carry(r1, a1, w)) {
      ++y;
      index += dy;
    }
    if (fr_carry(r2, a2, w)) {
      ++z;
      index += dz;
    }
  }

  /// Discrete depth of the current voxel (§3).
  std::int64_t depth(std::int64_t c) const { return floor_div(w * x + a1 * y + a2 * z + c, w); }
};

}  // namespace drc
