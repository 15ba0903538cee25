// fr_bits — the FR first hit, bit-sliced: one AND decides 64 (or 512) voxels.
//
// Computes: the first hit of every FR ray (k1, k2) of a tile (depth of fr-lines.md §3, hit_x,
//   value), front to back over the slices x of the normalized frame. Slice x, binarized at the
//   threshold, is the ray image's bit matrix shifted by whole cells (F1(x) - Y + 1, F2(x) - Z + 1)
//   (§4; harness/core/bit_slices.hpp). The tile keeps one "alive" bit per ray (rays that cross
//   the volume and have not hit yet); per slice and per kept piece of a slice row (up to 7 words):
//     hits = alive & shift(piece, F2(x)),   alive &= ~hits,
//   and every new hit gets its depth from per-frame tables (no division) and its value from the
//   slice copy. Rows whose rays have all hit are skipped; slices and rows without kept words cost
//   a load or two. Only the first hit: other projections are refused by the registry.
// Prepare (the kernel's prepare hook, timed apart): the SliceLayout copy of the volume for the
//   view class (harness/core/slice_layout.hpp, without its max grid), then its slices binarized
//   at the threshold (BitSlices: a vectorized compare pass). The result serves every view of the
//   same class (dims, major axis, signs) and the same binarized threshold: a camera moving within
//   the class prepares nothing; a threshold change re-binarizes the copy, a class change rebuilds
//   both (PreparedCache: prepare_from keeps the copy across a threshold change). Every dtype
//   (uint8, uint16, float32 with NaN) changes only the binarization.
//   Without a prepared object (a bare cast()) each call prepares its own: correct, slow.
// Source: shared/design/bit-slice.md; fr-lines.md §2-4, §6; Salam-Nehlig-Andres 1999.
// Guarantees: integer arithmetic only; bit-identical ray image to fr_ray (depth, hit_x, value)
//   in both modes, rays.rectangle, rays.crossing, rays.hit equal to fr_ray's, and visits.total +
//   visits.skipped = fr_ray's visits.total. A voxel is *tested* when its bit is ANDed with its
//   live ray (its word is kept), *skipped* when proven empty by a zero word (not kept), or, in
//   visit-all mode, when its ray had already hit. Timed frames count tested voxels with a popcount
//   per piece and skipped ones in closed form (harness/core/ray_counts.hpp); the verify
//   instantiation marks every voxel (VisitCounts::add / skip) so the verifier checks that each is
//   decided exactly once (visit-all: all n0 n1 n2) or exactly the front set (first hit).
// Cost: per kept piece ~20 vector instructions (AVX-512 F/VBMI2/VPOPCNTDQ: funnel shift, AND,
//   popcount), per hit O(1); a portable 64-bit path (no AVX-512) computes the same bits word by
//   word. Memory: the copy (one voxel per voxel) plus at most one bit per voxel.
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <vector>
#if defined(__AVX512F__) && defined(__AVX512VBMI2__) && defined(__AVX512VPOPCNTDQ__)
#include <immintrin.h>
#define DRC_FR_BITS_AVX512 1
#endif

#include "harness/core/bit_slices.hpp"
#include "harness/core/fr_walk.hpp"
#include "harness/core/prefetch.hpp"
#include "harness/core/ray_counts.hpp"
#include "harness/core/slice_layout.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

// Zero words on both sides of every alive row: a piece of n <= 7 words shifted onto words
// [q, q + n] with q >= -n stays inside them, so the vector path loads and stores 8 whole words.
constexpr std::int64_t kMargin = 8;
// Zero entries on both sides of the per-frame z tables (reads for lanes outside the slice row).
constexpr std::int64_t kTablePad = 64;

/// The naive depth of §3 as per-frame tables in the copy's order (y = Y-1-yr, z = Z-1-zr):
///   depth(x, yr, zr) = x + qy[yr] + qz[zr] + (ry[yr] + rz[zr] >= w)   (DepthTables, reversed).
/// qz, rz are indexed by zr + kTablePad. Rebuilt when the view's line changes: O(Y + Z).
struct FrameTables {
  std::int64_t w = 0, a1 = -1, a2 = -1, X = -1, Y = -1, Z = -1;
  std::vector<std::int64_t> qy, ry, qz, rz;
  // Where a crossing ray leaves the volume: min(row_exit[k1 - k1_min], col_exit[k2 - k2_min]).
  std::vector<std::int64_t> row_exit, col_exit;

  bool matches(const View& v) const {
    return w == v.w() && a1 == v.a1() && a2 == v.a2() && X == v.X() && Y == v.Y() && Z == v.Z();
  }
  void build(const View& v) {
    const DepthTables t(v);
    w = v.w();
    a1 = v.a1();
    a2 = v.a2();
    X = v.X();
    Y = v.Y();
    Z = v.Z();
    row_exit.resize(static_cast<std::size_t>(v.k1_count()));
    for (std::int64_t k1 = v.k1_min(); k1 <= v.k1_max(); ++k1) {
      row_exit[static_cast<std::size_t>(k1 - v.k1_min())] = projection_exit(v, a1, k1, Y);
    }
    col_exit.resize(static_cast<std::size_t>(v.k2_count()));
    for (std::int64_t k2 = v.k2_min(); k2 <= v.k2_max(); ++k2) {
      col_exit[static_cast<std::size_t>(k2 - v.k2_min())] = projection_exit(v, a2, k2, Z);
    }
    qy.resize(static_cast<std::size_t>(Y));
    ry.resize(static_cast<std::size_t>(Y));
    for (std::int64_t yr = 0; yr < Y; ++yr) {
      qy[static_cast<std::size_t>(yr)] = t.qy[static_cast<std::size_t>(Y - 1 - yr)];
      ry[static_cast<std::size_t>(yr)] = t.ry[static_cast<std::size_t>(Y - 1 - yr)];
    }
    qz.assign(static_cast<std::size_t>(Z + 2 * kTablePad), 0);
    rz.assign(static_cast<std::size_t>(Z + 2 * kTablePad), 0);
    for (std::int64_t zr = 0; zr < Z; ++zr) {
      qz[static_cast<std::size_t>(zr + kTablePad)] = t.qz[static_cast<std::size_t>(Z - 1 - zr)];
      rz[static_cast<std::size_t>(zr + kTablePad)] = t.rz[static_cast<std::size_t>(Z - 1 - zr)];
    }
  }
};

template <class T>
struct Cast {
  const View& view;
  const BitSlices& bits;
  const T* copy;  // the slice copy: values of the hits
  const FrameTables& tables;
  RayImage& image;
  VisitCounts* visits;
  Addressing original;
};

/// A hit whose value is read at the end of its slice: the read is a cache miss into the copy
/// (hits are sparse), so it is prefetched when the hit is found and completed once the rest of
/// the slice has been cast, many misses in flight instead of one at a time.
struct PendingValue {
  std::size_t slot;
  std::size_t index;  // element of the copy
};

/// Per-thread scratch, reused across tiles.
struct Scratch {
  std::vector<std::uint64_t> alive;    // rows x stride words, kMargin zero words on each side
  std::vector<std::int64_t> live;      // live rays per row
  std::vector<std::uint64_t> before;   // verify: the row's alive words before the slice
  std::vector<std::uint64_t> covered;  // verify: bits of the row covered by kept words
  // Hits of the current slice whose value is on its way, at most the tile's crossing rays. A
  // raw buffer: a vector's growth path would be a call in the hit loop, after which the loop
  // reloads every pointer it holds.
  std::unique_ptr<PendingValue[]> pending;
  // Vector path: the hit words of the current slice and their ids (row << 32 | word), at most
  // one per live ray, plus the 8 lanes of the last compressed store.
  std::unique_ptr<std::uint64_t[]> hit_words, hit_ids;
  std::size_t pending_capacity = 0;
};

/// Prefetches what the cast of a slice reads (its row index, pieces and kept words: contiguous
/// arrays), one slice ahead: hardware prefetchers do not follow the jump from one slice's
/// arrays to the next one's. Side by side (fr_bits 512^3, 3 rounds), one slice ahead cast in
/// 0.94-0.98x the time of two, and four took 1.03x the time of one; L2 prefetches (two or four
/// ahead) 1.08-1.10x. harness/core/prefetch.hpp: why these calls were once compiled to nothing.
constexpr std::int64_t kPrefetchSlices = 1;
void prefetch_slice(const BitSlices::Slice& sl, std::int64_t Y) {
  prefetch_lines(sl.row_begin.data(), static_cast<std::size_t>(Y + 1) * sizeof(std::uint32_t));
  prefetch_lines(sl.pieces.data(), sl.pieces.size() * sizeof(BitPiece));
  prefetch_lines(sl.words.data(), sl.words.size() * sizeof(std::uint64_t));
}

/// Sets bits [lo, hi) of a row of words (lo < hi).
void set_bits(std::uint64_t* row, std::int64_t lo, std::int64_t hi) {
  const std::int64_t wl = lo >> 6, wh = (hi - 1) >> 6;
  const std::uint64_t ml = ~std::uint64_t{0} << (lo & 63);
  const std::uint64_t mh = ~std::uint64_t{0} >> (63 - ((hi - 1) & 63));
  if (wl == wh) {
    row[wl] |= ml & mh;
    return;
  }
  row[wl] |= ml;
  for (std::int64_t k = wl + 1; k < wh; ++k) row[k] = ~std::uint64_t{0};
  row[wh] |= mh;
}

/// First x with F(x) >= k (F = floor((a x + c) / w)), or X if none.
std::int64_t first_x(const View& v, std::int64_t a, std::int64_t k) {
  if (a == 0) return v.c() / v.w() >= k ? 0 : v.X();
  return std::max<std::int64_t>(0, ceil_div(k * v.w() - v.c(), a));
}

#if defined(DRC_FR_BITS_AVX512)
/// What every piece of a slice shares in the vector path: the shift, and the voxels a piece of
/// n words covers once shifted (all bits, the row's last word cut at Z), for n = 0..7 and
/// last or not, so that a piece's step does no mask arithmetic of its own.
struct SliceShift {
  __m512i vsr;
  __m512i extent[16];  // [n | last << 3], lanes 0..n (lane n: the carry)

  SliceShift() = default;  // the portable path's: unused
  SliceShift(int sr, std::uint64_t tail) : vsr(_mm512_set1_epi64(sr)) {
    const __m512i zero = _mm512_setzero_si512();
    for (unsigned n = 0; n < 8; ++n) {
      const auto kn = static_cast<__mmask8>((1u << n) - 1);
      for (unsigned last = 0; last < 2; ++last) {
        __m512i ev = _mm512_maskz_set1_epi64(kn, -1);
        if (last != 0 && n > 0) {
          ev = _mm512_mask_set1_epi64(ev, static_cast<__mmask8>(1u << (n - 1)),
                                      static_cast<long long>(tail));
        }
        extent[n | last << 3] =
            _mm512_shldv_epi64(ev, _mm512_maskz_alignr_epi64(0xFF, ev, zero, 7), vsr);
      }
    }
  }
};

/// One piece of n <= 7 words (`d`) in the vector path, shifted onto the alive words at `at`
/// (lanes 0..n): the tested voxels (live rays on the piece's extent) counted into `tested_v`,
/// the hits cleared from alive. Returns the mask of hit words; `h` holds them. `last`: the
/// piece ends at the row's last word. Verify: the extent is also or-ed into `covered`.
template <bool Verify, bool Branchless = false>
inline __mmask8 piece_simd(const std::uint64_t* d, std::uint32_t n, bool last, std::uint64_t* at,
                           std::uint64_t* covered, const SliceShift& shift, __m512i& tested_v,
                           __m512i& h) {
  const auto kn = static_cast<__mmask8>((1u << n) - 1);
  const __m512i dv = _mm512_maskz_loadu_epi64(kn, d);
  // Lane k: (d[k] << sr) | (d[k-1] >> (64 - sr)); lane n is the carry word.
  const __m512i sh = _mm512_shldv_epi64(
      dv, _mm512_maskz_alignr_epi64(0xFF, dv, _mm512_setzero_si512(), 7), shift.vsr);
  const __m512i es = shift.extent[n | (last ? 8u : 0u)];
  const __m512i a = _mm512_loadu_si512(at);
  tested_v = _mm512_add_epi64(tested_v, _mm512_popcnt_epi64(_mm512_and_si512(a, es)));
  if constexpr (Verify)
    _mm512_storeu_si512(covered, _mm512_or_si512(_mm512_loadu_si512(covered), es));
  const __mmask8 kh = _mm512_test_epi64_mask(a, sh);
  if (Branchless || kh != 0) {
    h = _mm512_and_si512(a, sh);
    _mm512_storeu_si512(at, _mm512_xor_si512(a, h));  // a & ~sh
  }
  return kh;
}
#endif

/// One slice row of a tile, front to back: the pieces of row yr of slice x ANDed with the
/// alive bits of tile row i. `s` is the tile bit of zr = 0 (may be negative).
template <class T, bool Verify, bool Simd>
struct RowStep {
  const Cast<T>& c;
  std::int64_t x, yr, i, s, C, W, Wz;
  std::uint64_t tail;  // valid bits of a row's last word
  std::uint64_t* arow;
  std::uint64_t* covered;        // Verify only (margins like arow)
  std::size_t slot0;             // ray image slot of (k1 = r0 + i, k2 = c0)
  std::int64_t row_exit;         // exit of the row's rays' y projection
  const std::int64_t* col_exit;  // [j]: exit of the z projection of tile column j
  std::int64_t& live;
  PendingValue*& pending;  // next free entry of Scratch::pending
  std::uint64_t& tested;
  std::uint64_t& hits;
  std::uint64_t& behind;  // voxels behind the hits (in the volume): not decided in first-hit mode

  void record(std::uint64_t h, std::int64_t t) {
    const FrameTables& tb = c.tables;
    const std::int64_t base = x + tb.qy[static_cast<std::size_t>(yr)];
    const std::int64_t ty = tb.w - tb.ry[static_cast<std::size_t>(yr)];
    const auto row = static_cast<std::size_t>((x * c.bits.Y() + yr) * c.bits.Z());
    live -= std::popcount(h);
    hits += static_cast<std::uint64_t>(std::popcount(h));
    // The values of a word's hits lie within 64 consecutive elements of the copy: its first and
    // last hit's lines are fetched once, not one fetch per hit.
    __builtin_prefetch(c.copy + row + static_cast<std::size_t>(64 * t + std::countr_zero(h) - s));
    __builtin_prefetch(c.copy + row +
                       static_cast<std::size_t>(64 * t + 63 - std::countl_zero(h) - s));
    for (; h != 0; h &= h - 1) {
      const std::int64_t j = 64 * t + std::countr_zero(h);
      const std::int64_t zr = j - s;
      const auto z = static_cast<std::size_t>(zr + kTablePad);
      const std::size_t slot = slot0 + static_cast<std::size_t>(j);
      behind += static_cast<std::uint64_t>(std::min(row_exit, col_exit[j]) - x);
      c.image.depth[slot] = static_cast<std::int32_t>(base + tb.qz[z] + (tb.rz[z] >= ty ? 1 : 0));
      c.image.hit_x[slot] = static_cast<std::int32_t>(x);
      *pending++ = {slot, row + static_cast<std::size_t>(zr)};
    }
  }

  /// Extent of piece word k (0..n-1) in the row: all bits, or the row's valid tail.
  std::uint64_t extent(std::uint32_t word, std::uint32_t k, std::uint32_t n) const {
    if (k >= n) return 0;
    return static_cast<std::int64_t>(word) + k == Wz - 1 ? tail : ~std::uint64_t{0};
  }

  void piece_portable(const std::uint64_t* d, std::uint32_t word, std::uint32_t n, std::int64_t q,
                      int sr) {
    for (std::uint32_t k = 0; k <= n; ++k) {
      const std::uint64_t cur = k < n ? d[k] : 0, prev = k > 0 ? d[k - 1] : 0;
      const std::uint64_t ecur = extent(word, k, n), eprev = k > 0 ? extent(word, k - 1, n) : 0;
      const std::uint64_t sh = sr == 0 ? cur : (cur << sr) | (prev >> (64 - sr));
      const std::uint64_t es = sr == 0 ? ecur : (ecur << sr) | (eprev >> (64 - sr));
      const std::int64_t t = q + k;
      const std::uint64_t a = arow[t];
      tested += static_cast<std::uint64_t>(std::popcount(a & es));
      if constexpr (Verify) covered[t] |= es;
      const std::uint64_t h = a & sh;
      if (h != 0) {
        arow[t] = a & ~h;
        record(h, t);
      }
    }
  }

#if defined(DRC_FR_BITS_AVX512)
  void piece_avx512(const std::uint64_t* d, std::uint32_t word, std::uint32_t n, std::int64_t q,
                    const SliceShift& shift, __m512i& tested_v) {
    __m512i h;
    const __mmask8 kh =
        piece_simd<Verify>(d, n, static_cast<std::int64_t>(word) + n == Wz, arow + q,
                           Verify ? covered + q : nullptr, shift, tested_v, h);
    if (kh == 0) return;
    alignas(64) std::uint64_t hw[8];
    _mm512_store_si512(hw, h);
    for (unsigned m = kh; m != 0; m &= m - 1) {
      const int k = std::countr_zero(m);
      record(hw[k], q + k);
    }
  }
#endif
};

// Long: the timed cast of one tile, slice by slice as bit-slice.md lays it out (alive rays, then
// per slice the shifted AND, hits, dead rows), its steps commented; its state is the loop's.
template <class T, bool Early, bool Verify, bool Simd>
void cast_tile(const Cast<T>& c, const Tile& tile, Counters& counters) {
  if (tile.r1 <= tile.r0 || tile.c1 <= tile.c0) return;
  const View& v = c.view;
  const BitSlices& bits = c.bits;
  const std::int64_t X = v.X(), Y = v.Y(), Z = v.Z(), w = v.w(), a1 = v.a1(), a2 = v.a2();
  const std::int64_t r0 = tile.r0, c0 = tile.c0, c1 = tile.c1;
  const std::int64_t R = tile.r1 - tile.r0, C = tile.c1 - tile.c0;
  const std::int64_t W = (C + 63) / 64, stride = W + 2 * kMargin, Wz = bits.row_words();
  const std::uint64_t tail = Z % 64 == 0 ? ~std::uint64_t{0} : (std::uint64_t{1} << (Z % 64)) - 1;
  thread_local Scratch scratch;
  scratch.alive.assign(static_cast<std::size_t>(R * stride), 0);
  scratch.live.assign(static_cast<std::size_t>(R), 0);
  if constexpr (Verify) {
    scratch.before.assign(static_cast<std::size_t>(stride), 0);
    scratch.covered.assign(static_cast<std::size_t>(stride), 0);
  }
  counters.rays_rectangle += static_cast<std::uint64_t>(R * C);
  // Alive: the rays of the tile that cross the volume (a ray landing in any slice crosses it).
  std::int64_t row_lo = R, row_hi = 0;  // rows [row_lo, row_hi) may still hold live rays
  std::size_t crossing = 0;
  for (std::int64_t i = 0; i < R; ++i) {
    const K2Interval k2 = crossing_k2(v, r0 + i);
    const std::int64_t lo = std::max(k2.lo, c0) - c0, hi = std::min(k2.hi + 1, c1) - c0;
    if (lo >= hi) continue;
    std::uint64_t* row = scratch.alive.data() + i * stride + kMargin;
    set_bits(row, lo, hi);
    scratch.live[static_cast<std::size_t>(i)] = hi - lo;
    crossing += static_cast<std::size_t>(hi - lo);
    row_lo = std::min(row_lo, i);
    row_hi = std::max(row_hi, i + 1);
  }
  std::uint64_t tested = 0, hits = 0, skipped = 0, behind = 0;
  counters.rays_crossing += crossing;
  if (scratch.pending_capacity < crossing) {
    scratch.pending_capacity = crossing;
    scratch.pending = std::make_unique_for_overwrite<PendingValue[]>(crossing);
    scratch.hit_words = std::make_unique_for_overwrite<std::uint64_t[]>(crossing + 8);
    scratch.hit_ids = std::make_unique_for_overwrite<std::uint64_t[]>(crossing + 8);
  }
  PendingValue* const pending0 = scratch.pending.get();
  PendingValue* pending = pending0;
  const std::int64_t* tb_row_exit = c.tables.row_exit.data() + (r0 - v.k1_min());
  const std::int64_t* tb_col_exit = c.tables.col_exit.data() + (c0 - v.k2_min());
#if defined(DRC_FR_BITS_AVX512)
  __m512i tested_v = _mm512_setzero_si512();
#endif
  const std::int64_t x0 = std::max(first_x(v, a1, r0), first_x(v, a2, c0));
  std::int64_t F1 = v.F1(x0), F2 = v.F2(x0);
  std::int64_t rem1 = floor_mod(a1 * x0 + v.c(), w), rem2 = floor_mod(a2 * x0 + v.c(), w);
  // Dead rows are skipped, except where the verifier needs the voxels of dead rays (visit-all).
  constexpr bool kSkipDead = !Verify || Early;
  for (std::int64_t x = x0; x < X && row_lo < row_hi; ++x) {
    const std::int64_t o1 = F1 - Y + 1;  // k1 of yr = 0
    // F1, F2 never decrease: once the slice's window is past the rows or columns, so are all.
    if (o1 >= r0 + row_hi || F2 - Z + 1 >= c1) break;
    const BitSlices::Slice& sl = bits.slice(x);
    if (x + kPrefetchSlices < X) prefetch_slice(bits.slice(x + kPrefetchSlices), Y);
    if (Verify || !sl.pieces.empty()) {
      const std::int64_t s = F2 - Z + 1 - c0;  // tile bit of zr = 0
      const std::int64_t sq = floor_div(s, 64);
      const int sr = static_cast<int>(floor_mod(s, 64));
      const std::int64_t ya = std::max<std::int64_t>(0, r0 + row_lo - o1);
      const std::int64_t yb = std::min<std::int64_t>(Y, r0 + row_hi - o1);
      const std::uint32_t* row_begin = sl.row_begin.data();
#if defined(DRC_FR_BITS_AVX512)
      SliceShift shift;
      if constexpr (Simd) shift = SliceShift(sr, tail);
#endif
      if constexpr (!Verify) {
        // Timed: the pieces of rows [ya, yb) are one range; walking pieces rather than rows costs
        // nothing for empty rows and has no data-dependent branch per row (a dead row's pieces
        // find nothing: its alive words are zero).
        const BitPiece* pieces = sl.pieces.data();
        const std::uint64_t* words = sl.words.data();
        std::uint64_t* alive = scratch.alive.data();
        const auto row_step = [&](std::int64_t yr, std::int64_t i) {
          return RowStep<T, Verify, Simd>{c,
                                          x,
                                          yr,
                                          i,
                                          s,
                                          C,
                                          W,
                                          Wz,
                                          tail,
                                          alive + (i * stride + kMargin),
                                          nullptr,
                                          c.image.at(r0 + i, c0),
                                          tb_row_exit[i],
                                          tb_col_exit,
                                          scratch.live[static_cast<std::size_t>(i)],
                                          pending,
                                          tested,
                                          hits,
                                          behind};
        };
        // Vector path: no branch on the data per piece. Every piece stores its alive words back
        // and appends its hit words (compressed, with their row and word) to the slice's hit
        // list, which is recorded after the last piece. Pieces that hit and pieces that do not
        // alternate without a pattern; a branch per piece and a loop over its hit words measured
        // 5 % slower (spheres 512^3, cast only).
#if defined(DRC_FR_BITS_AVX512)
        std::uint64_t* const hit_words = scratch.hit_words.get();
        std::uint64_t* const hit_ids = scratch.hit_ids.get();
        std::size_t nh = 0;
        const __m512i lanes = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
        const std::int64_t at0 = (o1 - r0) * stride + kMargin + sq;  // + yr * stride + word
#endif
        const std::uint32_t p_end = row_begin[yb];
        for (std::uint32_t p = row_begin[ya]; p < p_end; ++p) {
          const BitPiece piece = pieces[p];
          const std::uint32_t n = piece.len(), word = piece.word();
          const std::int64_t q = static_cast<std::int64_t>(word) + sq;  // first word it lands on
          if (q + static_cast<std::int64_t>(n) < 0 || q >= W) continue;
          const std::int64_t yr = piece.row;
#if defined(DRC_FR_BITS_AVX512)
          if constexpr (Simd) {
            __m512i h;
            const __mmask8 kh = piece_simd<false, true>(
                words + piece.offset, n, static_cast<std::int64_t>(word) + n == Wz,
                alive + (at0 + yr * stride + word), nullptr, shift, tested_v, h);
            // Id of a hit word: its slice row yr (high half) and its word in the tile row.
            const __m512i ids = _mm512_add_epi64(_mm512_set1_epi64((yr << 32) + q), lanes);
            _mm512_storeu_si512(hit_words + nh, _mm512_maskz_compress_epi64(kh, h));
            _mm512_storeu_si512(hit_ids + nh, _mm512_maskz_compress_epi64(kh, ids));
            nh += static_cast<std::size_t>(std::popcount(static_cast<unsigned>(kh)));
            continue;
          }
#endif
          row_step(yr, yr + o1 - r0).piece_portable(words + piece.offset, word, n, q, sr);
        }
#if defined(DRC_FR_BITS_AVX512)
        for (std::size_t e = 0; Simd && e < nh; ++e) {
          const auto yr = static_cast<std::int64_t>(hit_ids[e] >> 32);
          const auto t = static_cast<std::int64_t>(hit_ids[e] & 0xFFFFFFFFu);
          row_step(yr, yr + o1 - r0).record(hit_words[e], t);
        }
#endif
      }
      // Verify: row by row, to mark every voxel of each slice row.
      for (std::int64_t yr = ya; Verify && yr < yb; ++yr) {
        const std::int64_t i = yr + o1 - r0;
        std::int64_t& live = scratch.live[static_cast<std::size_t>(i)];
        if (kSkipDead && live == 0) continue;
        std::uint64_t* arow = scratch.alive.data() + i * stride + kMargin;
        std::uint64_t* covered = nullptr;
        if constexpr (Verify) {
          std::copy(arow - kMargin, arow - kMargin + stride, scratch.before.begin());
          std::fill(scratch.covered.begin(), scratch.covered.end(), 0);
          covered = scratch.covered.data() + kMargin;
        }
        RowStep<T, Verify, Simd> step{c,
                                      x,
                                      yr,
                                      i,
                                      s,
                                      C,
                                      W,
                                      Wz,
                                      tail,
                                      arow,
                                      covered,
                                      c.image.at(r0 + i, c0),
                                      tb_row_exit[i],
                                      tb_col_exit,
                                      live,
                                      pending,
                                      tested,
                                      hits,
                                      behind};
        const std::uint32_t p_end = row_begin[yr + 1];
        for (std::uint32_t p = row_begin[yr]; p < p_end; ++p) {
          const BitPiece piece = sl.pieces[p];
          const std::uint32_t n = piece.len(), word = piece.word();
          const std::int64_t q = static_cast<std::int64_t>(word) + sq;  // first word it lands on
          if (q + static_cast<std::int64_t>(n) < 0) continue;
          if (q >= W) break;
          const std::uint64_t* d = sl.words.data() + piece.offset;
#if defined(DRC_FR_BITS_AVX512)
          if constexpr (Simd) {
            step.piece_avx512(d, word, n, q, shift, tested_v);
          } else {
            step.piece_portable(d, word, n, q, sr);
          }
#else
          step.piece_portable(d, word, n, q, sr);
#endif
        }
        if constexpr (Verify) {
          // Every voxel of the slice row on the tile: tested (kept word, live ray), skipped
          // (zero word, live ray; or a dead ray in visit-all mode), or nothing (dead ray, first
          // hit: it is behind the hit).
          const std::int64_t ja = std::max<std::int64_t>(0, s), jb = std::min(C, s + Z);
          const std::uint64_t* before = scratch.before.data() + kMargin;
          const Addressing& o = c.original;
          const std::int64_t row_index = o.origin + x * o.sx + (Y - 1 - yr) * o.sy;
          for (std::int64_t j = ja; j < jb; ++j) {
            const bool is_live = ((before[j >> 6] >> (j & 63)) & 1) != 0;
            const auto index = static_cast<std::size_t>(row_index + (Z - 1 - (j - s)) * o.sz);
            if (is_live && ((covered[j >> 6] >> (j & 63)) & 1) != 0) {
              c.visits->add(index);
            } else if (is_live || !Early) {
              c.visits->skip(index);
              ++skipped;
            }
          }
        }
      }
      for (const PendingValue* p = pending0; p != pending; ++p) {
        c.image.value[p->slot] = static_cast<float>(c.copy[p->index]);
      }
      pending = pending0;
      if constexpr (kSkipDead) {
        while (row_lo < row_hi && scratch.live[static_cast<std::size_t>(row_lo)] == 0) ++row_lo;
        while (row_hi > row_lo && scratch.live[static_cast<std::size_t>(row_hi - 1)] == 0) --row_hi;
      }
    }
    if (fr_carry(rem1, a1, w)) ++F1;
    if (fr_carry(rem2, a2, w)) ++F2;
  }
#if defined(DRC_FR_BITS_AVX512)
  alignas(64) std::uint64_t lanes[8];
  _mm512_store_si512(lanes, tested_v);
  for (std::uint64_t l : lanes) tested += l;
#endif
  counters.voxels_tested += tested;
  counters.rays_hit += hits;
  if constexpr (Verify) {
    counters.voxels_proven_empty += skipped;
  } else {
    // Every voxel in front of and including each hit (first hit: the tile's voxels less those
    // behind the hits), or of each ray (visit-all), was tested or skipped exactly once (the verify
    // instantiation marks each and the verifier checks it; tests demand both counts agree).
    const std::uint64_t decided = tile_voxels(v, tile) - (Early ? behind : 0);
    counters.voxels_proven_empty += decided - tested;
  }
}

/// The bits for (volume, view, params): the SliceLayout copy for the class, then binarized.
std::shared_ptr<const BitSlices> build_bits(const Volume& volume, const View& view,
                                            const RenderParams& params) {
  auto layout = std::make_shared<const SliceLayout>(volume, view, /*with_max_grid=*/false);
  return std::make_shared<const BitSlices>(std::move(layout), params.threshold);
}

template <bool Simd>
void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  const View& view = in.view;
  if (in.params.projection != Projection::first_hit) {
    throw std::invalid_argument("fr_bits computes only the first_hit projection");
  }
  const auto* bits = static_cast<const BitSlices*>(in.prepared);
  std::shared_ptr<const BitSlices> own;
  if (bits == nullptr) {
    own = build_bits(in.volume, view, in.params);
    bits = own.get();
  }
  if (!bits->serves(view, in.volume.dtype(), in.params.threshold)) {
    throw std::invalid_argument(fmt::format(
        "fr_bits: the prepared bit slices (threshold {}) were built for another volume, view "
        "class or threshold than {} at threshold {}",
        bits->threshold(), view.describe(), in.params.threshold));
  }
  thread_local FrameTables tables;
  if (!tables.matches(view)) tables.build(view);
  const Addressing original = original_addressing(view);
  with_voxels(in.volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    const Cast<T> c{view,       *bits,   bits->layout().template data<T>(), tables, *out.rays,
                    out.visits, original};
    const bool early = in.params.early_termination;
    if (out.visits != nullptr) {
      if (early)
        cast_tile<T, true, true, Simd>(c, tile, counters);
      else
        cast_tile<T, false, true, Simd>(c, tile, counters);
    } else {
      if (early)
        cast_tile<T, true, false, Simd>(c, tile, counters);
      else
        cast_tile<T, false, false, Simd>(c, tile, counters);
    }
  });
}

std::shared_ptr<const void> prepare(const Volume& volume, const View& view,
                                    const RenderParams& params) {
  return build_bits(volume, view, params);
}

bool serves(const void* prepared, const Volume& volume, const View& view,
            const RenderParams& params) {
  return static_cast<const BitSlices*>(prepared)->serves(view, volume.dtype(), params.threshold);
}

// A threshold change within the view class: the kept slice copy, binarized at the new threshold
// (one compare pass; the copy, the larger part of a class change, is shared, not rebuilt).
std::shared_ptr<const void> prepare_from(const void* kept, const Volume& volume, const View& view,
                                         const RenderParams& params) {
  const auto& bits = *static_cast<const BitSlices*>(kept);
  if (!bits.layout().layout_matches(view, volume.dtype())) return nullptr;
  return std::make_shared<const BitSlices>(bits.shared_layout(), params.threshold);
}

KernelInfo make_info(const char* name, const char* summary, KernelFn fn) {
  KernelInfo k{name,
               summary,
               "shared/design/bit-slice.md; fr-lines.md s2-4 (slice order, integer shifts)",
               /*integer_only=*/true,
               /*exactly_once=*/true,
               IndexSpace::rays,
               /*computes_normals=*/false,
               fn,
               &prepare};
  k.serves = &serves;
  k.whole_rows = true;  // a column split would re-walk each slice's pieces per column tile
  k.prepare_from = &prepare_from;
  k.projections = projection_bit(Projection::first_hit);  // the bits answer "first >= threshold"
  k.reference = "full_scan";  // the verifiers' independent traversal of the same FR rays
  return k;
}

}  // namespace

bool fr_bits_simd() {
#if defined(DRC_FR_BITS_AVX512)
  return true;
#else
  return false;
#endif
}

KernelInfo fr_bits_kernel() {
#if defined(DRC_FR_BITS_AVX512)
  constexpr bool kSimd = true;
#else
  constexpr bool kSimd = false;
#endif
  return make_info("fr_bits",
                   "the FR first hit bit-sliced: binarized slices shifted and ANDed with the live "
                   "rays, 64-512 voxels per instruction",
                   &run<kSimd>);
}

KernelInfo fr_bits_portable_kernel() {
  return make_info("fr_bits_portable",
                   "fr_bits on its portable 64-bit word path (what a machine without AVX-512 runs)",
                   &run<false>);
}

}  // namespace drc
