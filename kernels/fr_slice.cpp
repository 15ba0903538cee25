// fr_slice — the FR rays of fr_ray, traversed slice by slice (shear-warp order, integer shifts).
//
// Computes: for the rays (k1, k2) of a tile, front to back over the slices x = 0..X-1 of the
//   normalized frame, each slice shifted by the whole-voxel offset (F1(x), F2(x)) onto the ray
//   image (fr-lines.md §4). In slice x the tile's rays that meet the volume are the rows
//   k1 in [F1(x)-Y+1, F1(x)] and, in every row, the contiguous run k2 in [F2(x)-Z+1, F2(x)]; each
//   run is tested 64 rays at a time (one SIMD compare -> a 64-bit object mask). Per ray it keeps
//   the first hit: discrete depth (§3, from per-view tables, no division), hit_x = x, value.
// Layout: the `prepare` hook builds a SliceLayout (harness/core/slice_layout.hpp), the volume
// copied
//   into the view's normalized frame with y and z reversed, so every run of a slice is
//   contiguous in memory whatever the major axis and signs. Without a prepared layout (a bare
//   cast()) the same sweep reads the original volume in place, with a stride, scalar.
// Empty-space skipping (first_hit, prepared layout; RenderParams::skip_bbox, skip_bricks, each
//   switchable): the layout's max grid (harness/core/slice_layout.hpp, threshold-independent) gives
//   per frame the exact occupied box of voxels >= threshold and per brick of 4 x 4 x 8 elements
//   (x, yr, zr) whether it may hold one. A band sweeps only the slices where its window meets the
//   box; a slice whose window (clipped to the box) covers no occupied brick costs O(bricks); in a
//   row only the runs of occupied bricks are tested. Skipped voxels are never read, the image is
//   unchanged bit for bit. visits.proven_empty: in timed frames, in closed form per tile as (voxels
//   in front of and including each hit, or the whole span; fr-lines.md §2 spans) - tested; the
//   verify instantiation walks every slice and marks each skipped voxel (VisitCounts::skip) so the
//   verifier checks tested + skipped coverage voxel by voxel, and tests demand both counts agree.
// Projections mip, xray, composite (project_tile): the same rays and slice order, each ray's
//   accumulator (harness/core/projection.hpp) fed front to back as in fr_ray: bit-identical ray
//   image (doubles included) and counters; no skipping there.
// Early termination: a "done" bit per ray of the band; a ray's bit is set at its first hit and
//   the ray is no longer tested (64-lane chunks that are all done are not loaded); each row keeps
//   the span [lo, hi) of k2 outside which every ray is done, and the band the rows still active.
//   With early termination off every voxel is tested exactly once (the done bits only keep the
//   first hit).
// Source: fr-lines.md §2-4, §6; Lacroute & Levoy 1994 for the slice order.
// Guarantees: integer arithmetic only; bit-identical to fr_ray in both modes: ray image (depth,
//   hit_x, value) and every counter (rays in the rectangle and crossing the volume are counted in
//   closed form per row, tested voxels as the active lanes of every chunk); with skipping on,
//   visits.tested + visits.proven_empty = fr_ray's visits.tested.
// Cost: per 64 voxels one vector load + compare, a few scalar bit operations, a popcount; per row
//   of a slice O(1) set-up; per hit O(1). The timed path never touches the visit counts: --verify
//   runs a separate instantiation.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <limits>
#include <stdexcept>
#include <vector>

#include "harness/core/fr_walk.hpp"
#include "harness/core/lane_test.hpp"
#include "harness/core/prefetch.hpp"
#include "harness/core/projection.hpp"
#include "harness/core/slice_layout.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

constexpr std::int64_t kLanes = 64;
// Done bits of a band: 2^18 rays = 32 KiB, so they stay in L1 while the band sweeps its slices.
constexpr std::int64_t kBandWords = std::int64_t{1} << 12;
// Prefetching the next slice pays where the copy streams from memory (512^3 in tiles of 200
// rays: 1.8 -> 3.3 G tests/s) and costs ~15% where it sits in the caches (128^3): only above this.
constexpr std::uint64_t kPrefetchBytes = std::uint64_t{8} << 20;

/// Bit l set iff voxels[index + l*stride] >= t, for l < count (count <= 64). Any stride; scalar.
template <class T>
std::uint64_t object_bits_strided(const T* voxels, std::int64_t index, std::int64_t stride,
                                  std::int64_t count, T t) {
  std::uint64_t bits = 0;
  for (std::int64_t l = 0; l < count; ++l) {
    bits |= std::uint64_t{voxels[index + l * stride] >= t} << l;
  }
  return bits;
}

/// 64 bits of a bit row starting at bit b (the row has a spare word past its last bit).
inline std::uint64_t bits_at(const std::uint64_t* row, std::int64_t b) {
  const auto q = static_cast<std::size_t>(b >> 6);
  const int r = static_cast<int>(b & 63);
  // (next << 1) << (63 - r) is next << (64 - r) without the undefined shift by 64 when r = 0.
  return (row[q] >> r) | ((row[q + 1] << 1) << (63 - r));
}
inline bool bit_set(const std::uint64_t* row, std::int64_t b) {
  return ((row[b >> 6] >> (b & 63)) & 1) != 0;
}

/// Prefetches the cache lines of elements [index, index + n) of `voxels` (prefetch_lines: a hint,
/// formed as integers, so a range past the copy is harmless).
template <class T>
inline void prefetch_run(const T* voxels, std::int64_t index, std::int64_t n) {
  prefetch_lines(
      reinterpret_cast<std::uintptr_t>(voxels) + static_cast<std::uintptr_t>(index) * sizeof(T),
      static_cast<std::size_t>(n) * sizeof(T));
}

/// The SliceLayout copy: (x, y, z) at x*Y*Z + (Y-1-y)*Z + (Z-1-z).
Addressing layout_addressing(const View& view) {
  const std::int64_t Y = view.Y(), Z = view.Z();
  return {(Y - 1) * Z + (Z - 1), Y * Z, -Z, -1};
}

/// Rays (k1, k2), k2 in [c0, c1), that cross the volume, in closed form: the y projection keeps
/// x in [xa, xb] (§2); there F2 climbs by steps of 0 or 1, so the k2 whose z is inside for some
/// such x form the one interval [F2(xa) - Z + 1, F2(xb)].
std::int64_t crossing_in_row(const View& v, std::int64_t k1, std::int64_t c0, std::int64_t c1) {
  const XInterval xs = fr_x_interval(v.a1(), v.c(), v.w(), k1, k1 + v.Y() - 1, v.X());
  if (xs.empty()) return 0;
  const std::int64_t lo = std::max(c0, v.F2(xs.first) - v.Z() + 1);
  const std::int64_t hi = std::min(c1 - 1, v.F2(xs.last));
  return std::max<std::int64_t>(0, hi - lo + 1);
}

/// The occupied box of voxels >= threshold in the SliceLayout's coordinates (x, yr, zr), from the
/// layout's slice, row and column maxima: exact, inclusive; `empty` when no voxel reaches it.
struct OccupiedBox {
  bool empty = true;
  std::int64_t x0 = 0, x1 = -1, yr0 = 0, yr1 = -1, zr0 = 0, zr1 = -1;
};

/// First and last i < n with m[i] passing the test (m padded by 64 entries); false if none.
template <class T>
bool occupied_range(const std::vector<T>& m, std::int64_t n, const LaneTest<T>& test,
                    std::int64_t& first, std::int64_t& last) {
  first = -1;
  for (std::int64_t i = 0; i < n; i += kLanes) {
    std::uint64_t bits = object_bits64(m.data() + i, test.t) & test.possible;
    if (n - i < kLanes) bits &= (std::uint64_t{1} << (n - i)) - 1;
    if (bits == 0) continue;
    if (first < 0) first = i + std::countr_zero(bits);
    last = i + 63 - std::countl_zero(bits);
  }
  return first >= 0;
}

template <class T>
OccupiedBox occupied_box(const SliceLayout& layout, const LaneTest<T>& test) {
  const MaxGrid<T>& g = layout.max_grid<T>();
  OccupiedBox b;
  b.empty = !(occupied_range(g.slice, layout.X(), test, b.x0, b.x1) &&
              occupied_range(g.row, layout.Y(), test, b.yr0, b.yr1) &&
              occupied_range(g.column, layout.Z(), test, b.zr0, b.zr1));
  return b;
}

template <class T>
struct Sweep {
  const View& view;
  const T* voxels;      // what the sweep reads: the SliceLayout copy or the original volume
  Addressing read;      // addressing of `voxels`
  Addressing original;  // addressing of the original volume (visit counts)
  const DepthTables& depth;
  LaneTest<T> test;
  RayImage& image;
  VisitCounts* visits;
  bool prefetch;  // software prefetch of the next slice's runs (volumes past the caches)
  // Empty-space skipping (SliceLayout copy only): the occupied box, and the max grid's bricks.
  const OccupiedBox* box = nullptr;
  const T* bricks = nullptr;  // null: no brick skipping
  std::int64_t bricks_y = 0, bricks_z = 0;
};

/// Per-thread scratch, reused across tiles.
struct Scratch {
  std::vector<std::uint64_t> done;             // one bit per ray of the band, row by row
  std::vector<std::int64_t> span_lo, span_hi;  // per row: k2 outside [lo, hi) are all done
};

struct SweepCount {
  std::uint64_t tests = 0, hits = 0, skipped = 0;
};

/// How a band is swept (one template parameter instead of four flags): Contiguous, `read` steps
/// by +1 along a run of k2 (the SliceLayout copy); Early, first_hit with early termination; Verify,
/// the untimed path that counts visits per voxel; Skip, empty-space skipping (s.box / s.bricks).
template <bool ContiguousRead, bool EarlyTermination, bool VerifyPath, bool SkipEmpty>
struct SweepMode {
  static constexpr bool contiguous = ContiguousRead, early = EarlyTermination, verify = VerifyPath,
                        skip = SkipEmpty;
};

/// The band's first slice and one past its last: slices before x0 hold none of the band's rays
/// (F1(x) < b0 or F2(x) < c0), so a tile of a long volume does not step through O(X) empty
/// slices (65536x1x1). With the occupied box (timed skipping path only: the verify path walks
/// every slice and marks each skipped voxel), only the slices where the band's window meets the
/// box: ray (k1, k2) is at yr = k1 + Y-1-F1(x), zr = k2 + Z-1-F2(x), so it meets the box's yr
/// range iff F1(x) in [k1 + Y-1-yr1, k1 + Y-1-yr0], and F1 never decreases. x0 >= x_end: none.
struct SliceRange {
  std::int64_t x0, x_end;
};
inline SliceRange band_slices(const View& v, const OccupiedBox* box, std::int64_t b0,
                              std::int64_t b1, std::int64_t c0, std::int64_t c1) {
  const std::int64_t X = v.X(), Y = v.Y(), Z = v.Z(), w = v.w(), a1 = v.a1(), a2 = v.a2();
  const auto first_x = [&](std::int64_t a, std::int64_t k) {  // F(x) >= k
    return fr_first_x(a, v.c(), w, k, X);
  };
  const auto last_x = [&](std::int64_t a, std::int64_t k) {  // F(x) <= k
    return fr_last_x(a, v.c(), w, k, X);
  };
  SliceRange r{std::max(first_x(a1, b0), first_x(a2, c0)), X};
  if (box != nullptr) {
    const OccupiedBox& b = *box;
    if (b.empty) return {0, 0};
    r.x0 = std::max({r.x0, b.x0, first_x(a1, b0 + Y - 1 - b.yr1), first_x(a2, c0 + Z - 1 - b.zr1)});
    r.x_end = 1 + std::min({b.x1, last_x(a1, b1 - 1 + Y - 1 - b.yr0),
                            last_x(a2, c1 - 1 + Z - 1 - b.zr0)});
  }
  return r;
}

/// A slice's window of rays, rows [k1a, k1b) x cols [k2a, k2b).
struct Window {
  std::int64_t k1a, k1b, k2a, k2b;
  bool empty() const { return k1a >= k1b || k2a >= k2b; }
};

/// The part of slice x's window inside the occupied box (in layout coordinates: yr = k1 + yr_off,
/// zr = k2 + zr_off); rows empty when the slice is outside the box.
inline Window clip_to_box(Window win, const OccupiedBox& b, std::int64_t x, std::int64_t yr_off,
                          std::int64_t zr_off) {
  if (b.empty || x < b.x0 || x > b.x1) {
    win.k1b = win.k1a;  // the whole slice is outside the box
    return win;
  }
  return {std::max(win.k1a, b.yr0 - yr_off), std::min(win.k1b, b.yr1 - yr_off + 1),
          std::max(win.k2a, b.zr0 - zr_off), std::min(win.k2b, b.zr1 - zr_off + 1)};
}

/// Whether any brick of the max grid under the (box-clipped) window of slice x holds a voxel that
/// may be an object: 64 bricks of a brick row per test.
template <class T>
bool any_occupied_brick(const Sweep<T>& s, const Window& win, std::int64_t x, std::int64_t yr_off,
                        std::int64_t zr_off) {
  const T threshold = s.test.t;
  const std::uint64_t possible = s.test.possible;
  const std::int64_t brick_x = x / SliceLayout::kBrickX;
  const std::int64_t g0 = (win.k2a + zr_off) / SliceLayout::kBrickZ;
  const std::int64_t g1 = (win.k2b - 1 + zr_off) / SliceLayout::kBrickZ;
  const std::int64_t by0 = (win.k1a + yr_off) / SliceLayout::kBrickY;
  const std::int64_t by1 = (win.k1b - 1 + yr_off) / SliceLayout::kBrickY;
  for (std::int64_t by = by0; by <= by1; ++by) {
    const T* grid = s.bricks + (brick_x * s.bricks_y + by) * s.bricks_z;
    for (std::int64_t g = g0; g <= g1; g += kLanes) {
      std::uint64_t bits = object_bits64(grid + g, threshold) & possible;
      if (g1 - g + 1 < kLanes) bits &= (std::uint64_t{1} << (g1 - g + 1)) - 1;
      if (bits != 0) return true;
    }
  }
  return false;
}

/// Walks the runs of occupied bricks of one brick row (grid) over rays k2 in [a, b) (zr = k2 +
/// zr_off): gap(lo, hi) for the rays under empty bricks, run(lo, hi) for the others, in order.
template <class T, class Gap, class Run>
void for_brick_runs(const Sweep<T>& s, const T* grid, std::int64_t a, std::int64_t b,
                    std::int64_t zr_off, Gap&& gap, Run&& run) {
  const T threshold = s.test.t;
  const std::uint64_t possible = s.test.possible;
  const std::int64_t zr_a = a + zr_off, zr_b = b + zr_off;
  const std::int64_t g_last = (zr_b - 1) / SliceLayout::kBrickZ;
  std::int64_t cursor = a;  // k2 below it are tested or skipped
  for (std::int64_t g = zr_a / SliceLayout::kBrickZ; g <= g_last; g += kLanes) {
    std::uint64_t bits = object_bits64(grid + g, threshold) & possible;
    if (g_last - g + 1 < kLanes) bits &= (std::uint64_t{1} << (g_last - g + 1)) - 1;
    while (bits != 0) {
      const int p = std::countr_zero(bits);
      const int q = std::countr_one(bits >> p);  // q <= 64 - p
      bits = q + p >= 64 ? 0 : bits & ~(((std::uint64_t{1} << q) - 1) << p);
      const std::int64_t run_a = std::max(a, (g + p) * SliceLayout::kBrickZ - zr_off);
      const std::int64_t run_b = std::min(b, (g + p + q) * SliceLayout::kBrickZ - zr_off);
      gap(cursor, run_a);
      run(run_a, run_b);
      cursor = run_b;
    }
  }
  gap(cursor, b);
}

/// After a hit in row i (first_hit): shrink the row's open span [span_lo, span_hi) past the rays
/// that are done, and the band's open rows [row_lo, row_hi) past rows with an empty span.
inline void retire_hits(const std::uint64_t* done, std::int64_t i, std::int64_t b0, std::int64_t c0,
                        std::int64_t* span_lo, std::int64_t* span_hi, std::int64_t& row_lo,
                        std::int64_t& row_hi) {
  while (span_lo[i] < span_hi[i] && bit_set(done, span_lo[i] - c0)) ++span_lo[i];
  while (span_hi[i] > span_lo[i] && bit_set(done, span_hi[i] - 1 - c0)) --span_hi[i];
  auto empty = [&](std::int64_t k) { return span_lo[k - b0] >= span_hi[k - b0]; };
  while (row_lo < row_hi && empty(row_lo)) ++row_lo;
  while (row_hi > row_lo && empty(row_hi - 1)) --row_hi;
}

/// Rows [b0, b1) x cols [c0, c1) of the ray image, front to back over every slice.
/// Contiguous: `read` steps by +1 along a run of k2 (the SliceLayout copy).
/// Skip: the sweep may skip empty space (s.box / s.bricks; Contiguous only): a skipped ray voxel
/// is counted in `skipped` exactly where it would have been tested.
// Longer than a screen on purpose: test_range and skip_range stay lambdas over the slice's locals,
// which the compiler keeps in registers across the hot loop; the other steps are named above.
template <class T, class Mode>
void sweep_band(const Sweep<T>& s, std::int64_t b0, std::int64_t b1, std::int64_t c0,
                std::int64_t c1, Scratch& scratch, SweepCount& count) {
  constexpr bool Contiguous = Mode::contiguous, Early = Mode::early, Verify = Mode::verify,
                 Skip = Mode::skip;
  static_assert(Contiguous || !Skip, "skipping needs the SliceLayout copy");
  const View& v = s.view;
  const std::int64_t Y = v.Y(), Z = v.Z(), w = v.w(), a1 = v.a1(), a2 = v.a2();
  const std::int64_t words = (c1 - c0 + kLanes - 1) / kLanes + 1;
  scratch.done.assign(static_cast<std::size_t>((b1 - b0) * words), 0);
  std::int64_t* span_lo = nullptr;
  std::int64_t* span_hi = nullptr;
  if constexpr (Early) {
    scratch.span_lo.assign(static_cast<std::size_t>(b1 - b0), c0);
    scratch.span_hi.assign(static_cast<std::size_t>(b1 - b0), c1);
    span_lo = scratch.span_lo.data();
    span_hi = scratch.span_hi.data();
  }
  // Step of the read index along a run (k2 + 1 is z - 1) and across rows (k1 + 1 is y - 1).
  const std::int64_t run_step = -s.read.sz, row_step = -s.read.sy;
  const std::int64_t orig_run_step = -s.original.sz, orig_row_step = -s.original.sy;
  // Locals, so the compiler keeps them in registers across the stores to the ray image.
  const T* const voxels = s.voxels;
  const T threshold = s.test.t;
  const std::uint64_t possible = s.test.possible;
  std::uint64_t tests = 0, hits = 0, skipped = 0;
  std::int64_t row_lo = b0, row_hi = b1;  // rows that may still hold active rays
  const SliceRange slices = band_slices(v, Skip && !Verify ? s.box : nullptr, b0, b1, c0, c1);
  for (SliceWalker walk(v, slices.x0); walk.x < slices.x_end; walk.step(a1, a2, w)) {
    const std::int64_t x = walk.x, F1 = walk.F1, F2 = walk.F2, r1 = walk.r1, r2 = walk.r2;
    // F1, F2 never decrease: once the slice's window is past the band, so are all later ones.
    if (F1 - Y + 1 >= row_hi || F2 - Z + 1 >= c1) break;
    const std::int64_t k1a = std::max(row_lo, F1 - Y + 1), k1b = std::min(row_hi, F1 + 1);
    const std::int64_t k2a = std::max(c0, F2 - Z + 1), k2b = std::min(c1, F2 + 1);
    if (k1a < k1b && k2a < k2b) {
      // Read index of ray (k1, k2) in this slice: slice0 + k1*row_step + k2*run_step.
      const std::int64_t slice0 = s.read.origin + x * s.read.sx + F1 * s.read.sy + F2 * s.read.sz;
      const std::int64_t orig0 =
          s.original.origin + x * s.original.sx + F1 * s.original.sy + F2 * s.original.sz;
      // The same rows one slice further: prefetched while this slice is tested, since a tile
      // narrower than the slice reads it as short runs the hardware prefetchers do not follow.
      const std::int64_t next_delta =
          s.read.sx + (r1 + a1 >= w ? s.read.sy : 0) + (r2 + a2 >= w ? s.read.sz : 0);
      // Rays k2 in [lo, hi) of row i (k1), not yet done, proven empty without a test.
      const auto skip_range = [&](std::int64_t i, std::int64_t k1, std::int64_t lo,
                                  std::int64_t hi) {
        if (lo >= hi) return;
        if constexpr (!Verify) {
          return;  // the timed path counts skipped voxels in closed form (sweep_tile)
        } else {
          const std::uint64_t* done = scratch.done.data() + i * words;
          for (std::int64_t j = lo; j < hi; j += kLanes) {
            const std::int64_t lanes = std::min(kLanes, hi - j);
            const std::uint64_t valid =
                lanes == kLanes ? ~std::uint64_t{0} : (std::uint64_t{1} << lanes) - 1;
            const std::uint64_t active = Early ? valid & ~bits_at(done, j - c0) : valid;
            skipped += static_cast<std::uint64_t>(std::popcount(active));
            if constexpr (Verify) {
              const std::int64_t o = orig0 + k1 * orig_row_step + j * orig_run_step;
              for (std::uint64_t m = active; m != 0; m &= m - 1) {
                s.visits->skip(static_cast<std::size_t>(o + std::countr_zero(m) * orig_run_step));
              }
            }
          }
        }
      };
      // Tests rays k2 in [lo, hi) of row i (k1); true if one of them hit.
      const auto test_range = [&](std::int64_t i, std::int64_t k1, std::int64_t lo,
                                  std::int64_t hi) {
        std::uint64_t* done = scratch.done.data() + i * words;
        const std::int64_t first = slice0 + k1 * row_step + lo * run_step;
        const std::int64_t n = hi - lo;
        if constexpr (Contiguous) {
          if (s.prefetch) prefetch_run(voxels, first + next_delta, n);
        }
        if constexpr (!Early) tests += static_cast<std::uint64_t>(n);
        bool row_hit = false;
        for (std::int64_t j = 0; j < n; j += kLanes) {
          const std::int64_t lanes = std::min(kLanes, n - j);
          const std::uint64_t valid =
              lanes == kLanes ? ~std::uint64_t{0} : (std::uint64_t{1} << lanes) - 1;
          const std::uint64_t done_bits = bits_at(done, lo - c0 + j);
          const std::uint64_t active = valid & ~done_bits;
          if constexpr (Early) {
            if (active == 0) continue;  // every ray of the chunk has hit: nothing is tested
            tests += static_cast<std::uint64_t>(std::popcount(active));
          }
          if constexpr (Verify) {
            const std::int64_t o = orig0 + k1 * orig_row_step + (lo + j) * orig_run_step;
            for (std::uint64_t m = Early ? active : valid; m != 0; m &= m - 1) {
              s.visits->add(static_cast<std::size_t>(o + std::countr_zero(m) * orig_run_step));
            }
          }
          std::uint64_t object;
          if constexpr (Contiguous) {
            object = object_bits64(voxels + first + j, threshold);  // padded: may read past n
          } else {
            object = object_bits_strided(voxels, first + j * run_step, run_step, lanes, threshold);
          }
          std::uint64_t fresh = object & possible & active;
          while (fresh != 0) {  // first hits: at most once per ray over the whole sweep
            const int l = std::countr_zero(fresh);
            fresh &= fresh - 1;
            const std::int64_t k2 = lo + j + l;
            done[(k2 - c0) >> 6] |= std::uint64_t{1} << ((k2 - c0) & 63);
            const std::size_t slot = s.image.at(k1, k2);
            s.image.depth[slot] = static_cast<std::int32_t>(s.depth.depth(x, F1 - k1, F2 - k2));
            s.image.hit_x[slot] = static_cast<std::int32_t>(x);
            s.image.value[slot] = static_cast<float>(voxels[first + (j + l) * run_step]);
            ++hits;
            row_hit = true;
          }
        }
        return row_hit;
      };
      // Layout coordinates of ray (k1, k2) in this slice: yr = k1 + yr_off, zr = k2 + zr_off.
      const std::int64_t yr_off = Y - 1 - F1, zr_off = Z - 1 - F2;
      // The occupied box as ray-image rows [box.k1a, box.k1b) and cols [box.k2a, box.k2b).
      Window box{k1a, k1b, k2a, k2b};
      if constexpr (Skip) {
        if (s.box != nullptr) box = clip_to_box(box, *s.box, x, yr_off, zr_off);
      }
      const std::int64_t brick_x = x / SliceLayout::kBrickX;
      bool k1b_skip = false;  // the whole slice window is empty (timed path: nothing to do)
      if constexpr (Skip && !Verify) {
        // No occupied brick under the window (box-clipped): the whole slice is skipped.
        if (s.bricks != nullptr && !box.empty() && !any_occupied_brick(s, box, x, yr_off, zr_off))
          box.k1b = box.k1a;
        if (box.empty()) k1b_skip = true;
      }
      for (std::int64_t k1 = k1a; k1 < (k1b_skip ? k1a : k1b); ++k1) {
        const std::int64_t i = k1 - b0;
        std::int64_t lo = k2a, hi = k2b;
        if constexpr (Early) {
          lo = std::max(lo, span_lo[i]);
          hi = std::min(hi, span_hi[i]);
          if (lo >= hi) continue;
        }
        bool row_hit = false;
        if constexpr (Skip) {
          if (k1 < box.k1a || k1 >= box.k1b || box.k2a >= box.k2b) {
            skip_range(i, k1, lo, hi);
            continue;
          }
          const std::int64_t a = std::max(lo, box.k2a), b = std::min(hi, box.k2b);
          if (a >= b) {
            skip_range(i, k1, lo, hi);
            continue;
          }
          skip_range(i, k1, lo, a);
          skip_range(i, k1, b, hi);
          if (s.bricks == nullptr) {
            row_hit = test_range(i, k1, a, b);
          } else {
            // Runs of occupied bricks along zr of this row's brick row; the gaps are skipped.
            const T* grid =
                s.bricks +
                (brick_x * s.bricks_y + (k1 + yr_off) / SliceLayout::kBrickY) * s.bricks_z;
            for_brick_runs(
                s, grid, a, b, zr_off,
                [&](std::int64_t gap_lo, std::int64_t gap_hi) {
                  skip_range(i, k1, gap_lo, gap_hi);
                },
                [&](std::int64_t run_lo, std::int64_t run_hi) {
                  if (test_range(i, k1, run_lo, run_hi)) row_hit = true;
                });
          }
        } else {
          row_hit = test_range(i, k1, lo, hi);
        }
        if constexpr (Early) {
          if (row_hit) {
            retire_hits(scratch.done.data() + i * words, i, b0, c0, span_lo, span_hi, row_lo,
                        row_hi);
          }
        }
      }
    }
    if constexpr (Early) {
      if (row_lo >= row_hi) break;  // every ray of the band has hit
    }
  }
  count.tests += tests;
  count.hits += hits;
  count.skipped += skipped;
}

/// Voxels of the tile's rays in front of and including each hit (Early; the whole span of a ray
/// without a hit), or of every ray (visit-all), from the O(1) spans of fr-lines.md §2: the y part
/// of the span depends on k1 only and the z part on k2 only, so a tile costs one division per row
/// and per column and a few compares per ray.
template <bool Early>
std::uint64_t front_voxels(const View& v, const Tile& tile, const RayImage& image) {
  thread_local std::vector<std::int64_t> col_lo, col_hi;
  // x range where F(x) - k lies in [0, extent - 1], clipped to [0, X - 1] (empty: lo > hi).
  const auto range = [&](std::int64_t a, std::int64_t k, std::int64_t extent, std::int64_t& lo,
                         std::int64_t& hi) {
    const XInterval r = fr_x_interval(a, v.c(), v.w(), k, k + extent - 1, v.X());
    lo = r.first;
    hi = r.last;
  };
  const auto cols = static_cast<std::size_t>(tile.c1 - tile.c0);
  col_lo.resize(cols);
  col_hi.resize(cols);
  for (std::int64_t k2 = tile.c0; k2 < tile.c1; ++k2) {
    range(v.a2(), k2, v.Z(), col_lo[static_cast<std::size_t>(k2 - tile.c0)],
          col_hi[static_cast<std::size_t>(k2 - tile.c0)]);
  }
  std::uint64_t total = 0;
  for (std::int64_t k1 = tile.r0; k1 < tile.r1; ++k1) {
    std::int64_t row_lo = 0, row_hi = -1;
    range(v.a1(), k1, v.Y(), row_lo, row_hi);
    if (row_lo > row_hi) continue;
    const std::int32_t* hit_x = image.hit_x.data() + image.at(k1, tile.c0);
    std::int64_t row_total = 0;
    for (std::size_t j = 0; j < cols; ++j) {
      const std::int64_t entry = std::max(row_lo, col_lo[j]);
      std::int64_t exit = std::min(row_hi, col_hi[j]);
      if constexpr (Early) {
        if (hit_x[j] >= 0) exit = hit_x[j];
      }
      row_total += std::max<std::int64_t>(0, exit - entry + 1);
    }
    total += static_cast<std::uint64_t>(row_total);
  }
  return total;
}

template <class T, class Mode>
void sweep_tile(const Sweep<T>& s, const Tile& tile, Counters& counters) {
  constexpr bool Early = Mode::early, Verify = Mode::verify, Skip = Mode::skip;
  if (tile.r1 <= tile.r0 || tile.c1 <= tile.c0) return;
  thread_local Scratch scratch;
  counters.rays_rectangle += static_cast<std::uint64_t>((tile.r1 - tile.r0) * (tile.c1 - tile.c0));
  for (std::int64_t k1 = tile.r0; k1 < tile.r1; ++k1) {
    counters.rays_crossing +=
        static_cast<std::uint64_t>(crossing_in_row(s.view, k1, tile.c0, tile.c1));
  }
  const std::int64_t words = (tile.c1 - tile.c0 + kLanes - 1) / kLanes + 1;
  const std::int64_t band = std::max<std::int64_t>(1, kBandWords / words);
  SweepCount count;
  for (std::int64_t b0 = tile.r0; b0 < tile.r1; b0 += band) {
    sweep_band<T, Mode>(s, b0, std::min(tile.r1, b0 + band), tile.c0, tile.c1, scratch, count);
  }
  counters.voxels_tested += count.tests;
  if constexpr (Skip && !Verify) {
    // Every voxel in front of and including each hit (first-hit), or of each ray (visit-all), was
    // tested or skipped exactly once (the verify instantiation marks each skipped voxel and the
    // verifier checks that coverage voxel by voxel; tests demand both counts agree).
    counters.voxels_proven_empty += front_voxels<Early>(s.view, tile, s.image) - count.tests;
  } else {
    counters.voxels_proven_empty += count.skipped;
  }
  counters.rays_hit += count.hits;
}

// The other projections (harness/core/projection.hpp) over the same rays in the same slice order:
// each ray's voxels reach its accumulator front to back (increasing x), as in fr_ray's walk, so
// every accumulator performs the same operations in the same order and the ray image is
// bit-identical to fr_ray's (doubles included). The accumulator lives in the ray image (loaded,
// fed, stored per voxel, as full_scan does); a ray row of a slice is contiguous in the image.
// mip and xray read every voxel (visits.total = n0 n1 n2); composite stops a ray once its opacity
// reaches the threshold (a done bit per ray, as first_hit's). No empty-space skipping here: a
// voxel below the threshold still counts for mip, xray and composite.
template <class T, class Acc, bool Contiguous, bool Verify>
void project_tile(const Sweep<T>& s, const RenderParams& params, const Tile& tile,
                  Counters& counters) {
  if (tile.r1 <= tile.r0 || tile.c1 <= tile.c0) return;
  const View& v = s.view;
  const ProjectionSetup setup(v, params);
  const std::int64_t X = v.X(), Y = v.Y(), Z = v.Z(), w = v.w(), a1 = v.a1(), a2 = v.a2();
  const std::int64_t c0 = tile.c0, c1 = tile.c1, b0 = tile.r0, b1 = tile.r1;
  counters.rays_rectangle += static_cast<std::uint64_t>((b1 - b0) * (c1 - c0));
  for (std::int64_t k1 = b0; k1 < b1; ++k1) {
    counters.rays_crossing += static_cast<std::uint64_t>(crossing_in_row(v, k1, c0, c1));
  }
  const std::int64_t words = (c1 - c0 + kLanes - 1) / kLanes + 1;
  thread_local std::vector<std::uint64_t> stopped;  // composite: rays past the opacity threshold
  stopped.assign(static_cast<std::size_t>((b1 - b0) * words), 0);
  const std::int64_t run_step = -s.read.sz, row_step = -s.read.sy;
  const std::int64_t orig_run_step = -s.original.sz, orig_row_step = -s.original.sy;
  RayImage& image = s.image;
  std::uint64_t tests = 0;
  const auto first_x = [&](std::int64_t a, std::int64_t k) {  // F(x) >= k
    return fr_first_x(a, v.c(), w, k, X);
  };
  const std::int64_t x0 = std::max(first_x(a1, b0), first_x(a2, c0));
  for (SliceWalker walk(v, x0); walk.x < X; walk.step(a1, a2, w)) {
    const std::int64_t x = walk.x, F1 = walk.F1, F2 = walk.F2;
    if (F1 - Y + 1 >= b1 || F2 - Z + 1 >= c1) break;
    const std::int64_t k1a = std::max(b0, F1 - Y + 1), k1b = std::min(b1, F1 + 1);
    const std::int64_t k2a = std::max(c0, F2 - Z + 1), k2b = std::min(c1, F2 + 1);
    const std::int64_t slice0 = s.read.origin + x * s.read.sx + F1 * s.read.sy + F2 * s.read.sz;
    const std::int64_t orig0 =
        s.original.origin + x * s.original.sx + F1 * s.original.sy + F2 * s.original.sz;
    for (std::int64_t k1 = k1a; k1 < k1b && k2a < k2b; ++k1) {
      std::uint64_t* stop = stopped.data() + (k1 - b0) * words;
      std::int64_t index = slice0 + k1 * row_step + k2a * run_step;
      std::int64_t original = orig0 + k1 * orig_row_step + k2a * orig_run_step;
      // Depth numerator w x + a1 y + a2 z + c of ray (k1, k2a)'s voxel; z falls by 1 per k2.
      std::int64_t numerator = w * x + a1 * (F1 - k1) + a2 * (F2 - k2a) + v.c();
      std::size_t slot = image.at(k1, k2a);
      for (std::int64_t k2 = k2a; k2 < k2b;
           ++k2, index += run_step, original += orig_run_step, numerator -= a2, ++slot) {
        if constexpr (std::is_same_v<Acc, CompositeRay<T>>) {
          if (bit_set(stop, k2 - c0)) continue;
        }
        ++tests;
        if constexpr (Verify) s.visits->add(static_cast<std::size_t>(original));
        Acc acc{};
        acc.load(image, slot, setup);
        const bool done = acc.add(s.voxels[index], numerator, x, setup);
        acc.store(image, slot, setup);
        if constexpr (std::is_same_v<Acc, CompositeRay<T>>) {
          if (done) stop[(k2 - c0) >> 6] |= std::uint64_t{1} << ((k2 - c0) & 63);
        }
      }
    }
  }
  counters.voxels_tested += tests;
  for (std::int64_t k1 = b0; k1 < b1; ++k1) {
    for (std::int64_t k2 = c0; k2 < c1; ++k2) {
      counters.rays_hit += projected_hit(image, image.at(k1, k2)) ? 1 : 0;
    }
  }
}

template <class T, bool Contiguous>
void dispatch_projection(const Sweep<T>& s, const RenderParams& params, const Tile& tile,
                         Counters& counters) {
  with_projection<T>(params, [&](auto acc) {
    using Acc = decltype(acc);
    if (s.visits != nullptr) {
      project_tile<T, Acc, Contiguous, true>(s, params, tile, counters);
    } else {
      project_tile<T, Acc, Contiguous, false>(s, params, tile, counters);
    }
  });
}

template <class T, bool Contiguous, bool Skip>
void dispatch(const Sweep<T>& s, bool early, const Tile& tile, Counters& counters) {
  if (s.visits != nullptr) {
    if (early)
      sweep_tile<T, SweepMode<Contiguous, true, true, Skip>>(s, tile, counters);
    else
      sweep_tile<T, SweepMode<Contiguous, false, true, Skip>>(s, tile, counters);
  } else {
    if (early)
      sweep_tile<T, SweepMode<Contiguous, true, false, Skip>>(s, tile, counters);
    else
      sweep_tile<T, SweepMode<Contiguous, false, false, Skip>>(s, tile, counters);
  }
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  const View& view = in.view;
  const auto* layout = static_cast<const SliceLayout*>(in.prepared);
  if (layout != nullptr && !layout->layout_matches(view, in.volume.dtype())) {
    throw std::invalid_argument(fmt::format(
        "fr_slice: the prepared slice layout was built for another volume or view class than {}",
        view.describe()));
  }
  DepthTables own_tables;
  const DepthTables* tables = nullptr;
  if (layout != nullptr && layout->tables_match(view)) {
    tables = &layout->depth_tables();
  } else {
    own_tables = DepthTables(view);
    tables = &own_tables;
  }
  const Addressing original = original_addressing(view);
  with_voxels(in.volume, [&](const auto* volume_voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(volume_voxels)>>;
    const LaneTest<T> test(in.params.threshold);
    const bool surface = in.params.projection == Projection::first_hit;
    if (layout != nullptr) {
      const bool prefetch = in.volume.byte_size() >= kPrefetchBytes;
      Sweep<T> s{view,      layout->data<T>(), layout_addressing(view),
                 original,  *tables,           test,
                 *out.rays, out.visits,        prefetch};
      if (!surface) {
        dispatch_projection<T, true>(s, in.params, tile, counters);
        return;
      }
      OccupiedBox box;
      if (in.params.skip_bbox) {
        box = occupied_box(*layout, test);
        s.box = &box;
      }
      if (in.params.skip_bricks) {
        s.bricks = layout->max_grid<T>().bricks.data();
        s.bricks_y = layout->bricks_y();
        s.bricks_z = layout->bricks_z();
      }
      if (s.box != nullptr || s.bricks != nullptr) {
        dispatch<T, true, true>(s, in.params.early_termination, tile, counters);
      } else {
        dispatch<T, true, false>(s, in.params.early_termination, tile, counters);
      }
    } else {
      const Sweep<T> s{view, volume_voxels, original,   original, *tables,
                       test, *out.rays,     out.visits, false};
      if (!surface) {
        dispatch_projection<T, false>(s, in.params, tile, counters);
      } else {
        dispatch<T, false, false>(s, in.params.early_termination, tile, counters);
      }
    }
  });
}

std::shared_ptr<const void> prepare(const Volume& volume, const View& view, const RenderParams&) {
  return std::make_shared<const SliceLayout>(volume, view);
}

// The layout serves every view of its class (dims, major axis, signs) and every threshold; the
// per-view depth tables are rebuilt by run() when the direction differs.
bool serves(const void* prepared, const Volume& volume, const View& view, const RenderParams&) {
  return static_cast<const SliceLayout*>(prepared)->layout_matches(view, volume.dtype());
}

}  // namespace

KernelInfo fr_slice_kernel() {
  KernelInfo k{
      "fr_slice",
      "the FR rays slice by slice: integer shifts of contiguous slices, 64-lane SIMD tests",
      "fr-lines.md s4 (shear-warp order, Lacroute-Levoy 1994); Salam-Nehlig-Andres 1999",
      /*integer_only=*/true,
      /*exactly_once=*/true,
      IndexSpace::rays,
      /*computes_normals=*/false,
      &run,
      &prepare};
  k.serves = &serves;
  k.projections = kAllProjections;  // mip, xray, composite over the same rays (project_tile)
  k.reads = kReadsSkip;             // empty-space skipping (--skip)
  k.reference = "full_scan";
  return k;
}

}  // namespace drc
