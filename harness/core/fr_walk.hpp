// The incremental walk of one FR ray (fr-lines.md §2, the paper's Algorithm 1 cleaned): from the
// entry x0, remainders r1 = (a1*x0 + c) mod w and r2 likewise; each step x += 1, r += a, and on
// r >= w: r -= w and y (or z) += 1. Integer adds and compares only. The walker also carries the
// voxel's linear index in the original volume, so mirrored axes cost nothing in the loop.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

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

/// fr-lines.md §2, the one place the x interval of an FR ray is computed. F(x) = floor((a x + c) /
/// w) with 0 <= a <= w is non-decreasing in x; when a == 0 it is the constant floor(c / w).
/// The first x >= 0 with F(x) >= k (a value >= X: none inside the volume's X slices).
inline std::int64_t fr_first_x(std::int64_t a, std::int64_t c, std::int64_t w, std::int64_t k,
                               std::int64_t X) {
  if (a == 0) return floor_div(c, w) >= k ? 0 : X;
  return std::max<std::int64_t>(0, ceil_div(k * w - c, a));
}
/// The last x <= X - 1 with F(x) <= k (a value < 0: none).
inline std::int64_t fr_last_x(std::int64_t a, std::int64_t c, std::int64_t w, std::int64_t k,
                              std::int64_t X) {
  if (a == 0) return floor_div(c, w) <= k ? X - 1 : -1;
  return std::min<std::int64_t>(X - 1, floor_div((k + 1) * w - c - 1, a));
}

/// The x in [0, X - 1] where F(x) lies in [lo, hi]: one interval, empty when first > last.
struct XInterval {
  std::int64_t first, last;
  bool empty() const { return first > last; }
};
/// A ray's span from the x intervals of its two projections (fr-lines.md §2 and its errata):
/// entry = the later entry, exit = the earlier exit; {0, -1} when they do not overlap.
inline RaySpan span_of(const XInterval& y, const XInterval& z) {
  const RaySpan s{std::max(y.first, z.first), std::min(y.last, z.last)};
  return s.empty() ? RaySpan{0, -1} : s;
}
inline XInterval fr_x_interval(std::int64_t a, std::int64_t c, std::int64_t w, std::int64_t lo,
                               std::int64_t hi, std::int64_t X) {
  return {fr_first_x(a, c, w, lo, X), fr_last_x(a, c, w, hi, X)};
}

/// The slice-order form of the walk (fr-lines.md §4): F1(x), F2(x) and their remainders at slice
/// x, advanced one slice at a time with fr_carry. fr_slice and full_scan step through it.
struct SliceWalker {
  std::int64_t x, F1, F2;  // F1(x), F2(x): ray (k1, k2) is at y = F1 - k1, z = F2 - k2
  std::int64_t r1, r2;     // (a1 x + c) mod w, (a2 x + c) mod w
  SliceWalker(const View& v, std::int64_t x0)
      : x(x0),
        F1(v.F1(x0)),
        F2(v.F2(x0)),
        r1(floor_mod(v.a1() * x0 + v.c(), v.w())),
        r2(floor_mod(v.a2() * x0 + v.c(), v.w())) {}
  /// To slice x + 1 (a1, a2, w passed in so they stay in registers).
  void step(std::int64_t a1, std::int64_t a2, std::int64_t w) {
    ++x;
    if (fr_carry(r1, a1, w)) ++F1;
    if (fr_carry(r2, a2, w)) ++F2;
  }
};

struct WalkTables;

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

  /// From a view's WalkTables: the same walker without a division.
  FrWalker(const WalkTables& t, std::int64_t k1, std::int64_t k2, std::int64_t x0);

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

/// What a ray's set-up needs from its view, without a division: F1, F2 and their remainders at
/// every x (from x = 0 by the FR recurrence, SliceWalker) and the normalized frame's addressing
/// of the original volume. A row's y interval and a column's z interval are one fr_x_interval
/// each, computed once per row or column by the kernel (span_of combines them). Built in O(X);
/// kernels keep one per thread and rebuild it when the view changes (matches).
struct WalkTables {
  std::int64_t w = 0, a1 = -1, a2 = -1, c = 0, X = -1, Y = -1, Z = -1;
  Addressing address{};
  std::vector<std::int64_t> F1, r1, F2, r2;  // [x]

  bool matches(const View& v) const {
    const Addressing o = original_addressing(v);
    return w == v.w() && a1 == v.a1() && a2 == v.a2() && c == v.c() && X == v.X() && Y == v.Y() &&
           Z == v.Z() && address.origin == o.origin && address.sx == o.sx && address.sy == o.sy &&
           address.sz == o.sz;
  }
  void build(const View& v) {
    w = v.w();
    a1 = v.a1();
    a2 = v.a2();
    c = v.c();
    X = v.X();
    Y = v.Y();
    Z = v.Z();
    address = original_addressing(v);
    const auto n = static_cast<std::size_t>(X);
    F1.resize(n);
    r1.resize(n);
    F2.resize(n);
    r2.resize(n);
    SliceWalker sw(v, 0);
    for (std::size_t x = 0; x < n; ++x, sw.step(a1, a2, w)) {
      F1[x] = sw.F1;
      r1[x] = sw.r1;
      F2[x] = sw.F2;
      r2[x] = sw.r2;
    }
  }
  /// The x interval of row k1's y projection (y = F1(x) - k1 in [0, Y - 1]).
  XInterval row_interval(std::int64_t k1) const {
    return fr_x_interval(a1, c, w, k1, k1 + Y - 1, X);
  }
  /// The x interval of column k2's z projection (z = F2(x) - k2 in [0, Z - 1]).
  XInterval column_interval(std::int64_t k2) const {
    return fr_x_interval(a2, c, w, k2, k2 + Z - 1, X);
  }
};

inline FrWalker::FrWalker(const WalkTables& t, std::int64_t k1, std::int64_t k2, std::int64_t x0)
    : x(x0),
      y(t.F1[static_cast<std::size_t>(x0)] - k1),
      z(t.F2[static_cast<std::size_t>(x0)] - k2),
      r1(t.r1[static_cast<std::size_t>(x0)]),
      r2(t.r2[static_cast<std::size_t>(x0)]),
      a1(t.a1),
      a2(t.a2),
      w(t.w),
      index(t.address.origin + x0 * t.address.sx + y * t.address.sy + z * t.address.sz),
      dx(t.address.sx),
      dy(t.address.sy),
      dz(t.address.sz) {}

}  // namespace drc
