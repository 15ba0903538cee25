// full_scan — the paper's "volume" baseline: scan every voxel, keep per ray the nearest hit.
//
// Computes: for a tile [r0, r1) x [c0, c1) of FR rays (k1, k2), every voxel whose ray lies in the
//   tile, once: its ray (k1, k2) = (F1(x) - y, F2(x) - z) and, for voxels >= threshold, its naive
//   depth floor((w x + a1 y + a2 z + c) / w) (fr-lines.md §2–3). Per ray it keeps the voxel of
//   minimal depth (depth, major coordinate x, value). The tile's voxels are, in slice x, the rows
//   y in [F1(x) - r1 + 1, F1(x) - r0] and columns z in [F2(x) - c1 + 1, F2(x) - c0] (clipped to
//   the volume): a tile writes only its own rays, so tiles run in parallel without atomics.
// Source: Salam-Nehlig-Andres 1999 s5 ("volume", a scan of the whole discrete data space);
//   fr-lines.md §2–3 (the ray and depth of a voxel; depth strictly increases along a ray, so the
//   minimal depth is the first hit front to back).
// Guarantees: integer arithmetic only; every voxel is tested exactly once in every mode (early
//   termination does not apply: total = n0 * n1 * n2); the ray image equals fr_ray's bit for bit
//   and the ray counters (rectangle, crossing, hit) equal fr_ray's.
// Memory order: the innermost loop runs along original axis 0 (x fastest in memory), so it reads
//   a contiguous run of voxels (stride +1 or -1 where the axis is mirrored):
//   - axis 0 is Y or Z (not the major axis): slices x outermost, the run is a band row in y (or
//     z) of one slice; along it k1 (or k2) steps by -1 and the depth numerator by a1 (or a2);
//   - axis 0 is the major axis M: rows (z, y) outermost, the run is the x interval where
//     F1(x) - y and F2(x) - z stay in the tile; along it the depth grows by exactly 1 and the
//     rays follow the incremental FR walk (remainders, no multiplication).
// Empty blocks: on the timed first-hit path each run is read in blocks of kBlock voxels; a block
//   is first tested as a whole ("any voxel >= threshold?", an OR-reduction over contiguous memory
//   that the compiler vectorizes: AVX2/AVX-512 compares, 32-64 voxels per instruction), and only
//   blocks holding an object voxel are walked voxel by voxel. An empty block advances the walk in
//   O(1) (index, slot and depth numerator by adds; in major-inner runs the FR remainders by one
//   division per block). Each voxel is still tested exactly once (by its block's test) and
//   visits.total stays n0 * n1 * n2; the image is unchanged because an empty block records nothing.
//   The scan order is front to back along every ray, so on that path the first object voxel a
//   ray receives is its hit: later ones are dropped with one load, and the depth (a division) is
//   computed only for the hit.
// Cost: one load + one compare per voxel (vectorized in empty blocks), one division per recorded
//   depth; O(1) set-up per slice row or run and per block; O(1) per k1 row for rays.crossing (the
//   crossing k2 of a k1 row form one interval) and one test per ray for rays.hit.
#include <algorithm>
#include <limits>

#include "harness/core/fr_walk.hpp"
#include "harness/core/projection.hpp"
#include "kernels/kernels.hpp"

namespace drc {

namespace {

constexpr std::int64_t kBlock = 64;  // voxels per empty-block test

// "Is any of the n voxels at p an object?" in the voxel type, so the OR-reduction vectorizes
// without widening (integers: the threshold clamped to T's range first; floats compare as
// ThresholdTest does, NaN is never an object).
template <class T>
class BlockTest {
 public:
  explicit BlockTest(const ThresholdTest<T>& test) {
    if constexpr (std::is_integral_v<T>) {
      const std::int64_t t = test.t;
      all_ = t <= static_cast<std::int64_t>(std::numeric_limits<T>::min());
      none_ = t > static_cast<std::int64_t>(std::numeric_limits<T>::max());
      t_ = all_ || none_ ? T{0} : static_cast<T>(t);
    } else {
      t_ = test.t;
    }
  }
  bool any(const T* p, std::int64_t n) const {
    if constexpr (std::is_integral_v<T>) {
      if (none_) return false;
      if (all_) return n > 0;
    }
    bool found = false;
    for (std::int64_t i = 0; i < n; ++i) found |= p[i] >= t_;
    return found;
  }

 private:
  T t_{};
  bool all_ = false, none_ = false;
};

// Acc = void: first hit (the minimal depth); otherwise a projection accumulator
// (harness/core/projection.hpp) loaded, fed and stored per voxel: the scan feeds each ray's voxels
// in increasing x (slices outermost, or rows (y, z) in increasing order with x innermost; y and z
// never decrease along a ray), i.e. front to back, as fr_ray does.
template <class T, bool Verify, class Acc = void>
class TileScan {
 public:
  TileScan(const KernelInput& in, const Tile& tile, const T* voxels, FrameBuffers& out)
      : view_(in.view),
        tile_(tile),
        voxels_(voxels),
        is_object_(in.params.threshold),
        image_(*out.rays),
        visits_(out.visits),
        setup_(in.view, in.params) {
    const Dims& n = view_.dims();
    const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
    const auto& ax = view_.axes();
    const auto& sg = view_.signs();
    for (int i = 0; i < 3; ++i) step_[i] = sg[ax[i]] * stride[ax[i]];
    const IVec3 origin = view_.denormalize({0, 0, 0});
    base_ = origin[0] + n[0] * (origin[1] + n[1] * origin[2]);
    w_ = view_.w();
    a_[1] = view_.a1();
    a_[2] = view_.a2();
    c_ = view_.c();
    ext_[0] = view_.X();
    ext_[1] = view_.Y();
    ext_[2] = view_.Z();
  }

  // Scans the tile; returns the number of voxels tested.
  std::uint64_t scan() {
    const auto& ax = view_.axes();
    if (ax[0] == 0) return scan_major_inner();
    return scan_minor_inner(ax[1] == 0 ? 1 : 2);
  }

 private:
  // The timed first-hit path: the scan feeds each ray's voxels front to back (see Acc above), so
  // the first object voxel a ray receives is its minimal depth and later ones cannot win; the
  // depth (a division) is computed only for that one.
  void record_first(std::size_t slot, std::int64_t numerator, std::int64_t x, T v) {
    if (image_.depth[slot] >= 0) return;
    image_.depth[slot] = static_cast<std::int32_t>(numerator / w_);
    image_.hit_x[slot] = static_cast<std::int32_t>(x);
    image_.value[slot] = static_cast<float>(v);
  }

  void record(std::size_t slot, std::int64_t depth, std::int64_t x, T v) {
    const auto d = static_cast<std::int32_t>(depth);
    if (image_.depth[slot] < 0 || d < image_.depth[slot]) {
      image_.depth[slot] = d;
      image_.hit_x[slot] = static_cast<std::int32_t>(x);
      image_.value[slot] = static_cast<float>(v);
    }
  }

  void project(std::size_t slot, std::int64_t numerator, std::int64_t x, T v) {
    Acc acc{};
    acc.load(image_, slot, setup_);
    acc.add(v, numerator, x, setup_);
    acc.store(image_, slot, setup_);
  }

  void visit(std::int64_t index) {
    if constexpr (Verify) visits_->add(static_cast<std::size_t>(index));
  }

  // Original axis 0 is normalized axis j (1 = y, 2 = z); o is the other minor axis.
  std::uint64_t scan_minor_inner(int j) {
    const int o = 3 - j;
    // Tile band of each minor axis: k1 in [r0, r1), k2 in [c0, c1).
    const std::int64_t band_lo[3] = {0, tile_.r0, tile_.c0};
    const std::int64_t band_hi[3] = {0, tile_.r1 - 1, tile_.c1 - 1};
    // Slot of ray (k1, k2) is (k1 - k1_min) * cols + (k2 - k2_min); k_j steps by -1 per q_j.
    const std::int64_t slot_per[3] = {0, image_.cols, 1};
    const std::int64_t sj = step_[j], so = step_[o], sx = step_[0];
    const std::int64_t aj = a_[j], ao = a_[o];
    std::uint64_t tested = 0;
    for (std::int64_t x = 0; x < ext_[0]; ++x) {
      const std::int64_t f[3] = {0, view_.F1(x), view_.F2(x)};
      const std::int64_t j_first = std::max<std::int64_t>(0, f[j] - band_hi[j]);
      const std::int64_t j_last = std::min<std::int64_t>(ext_[j] - 1, f[j] - band_lo[j]);
      const std::int64_t o_first = std::max<std::int64_t>(0, f[o] - band_hi[o]);
      const std::int64_t o_last = std::min<std::int64_t>(ext_[o] - 1, f[o] - band_lo[o]);
      if (j_first > j_last || o_first > o_last) continue;
      const std::int64_t run = j_last - j_first + 1;
      for (std::int64_t qo = o_first; qo <= o_last; ++qo) {
        tested += static_cast<std::uint64_t>(run);
        std::int64_t k[3] = {0, 0, 0};
        k[o] = f[o] - qo;
        k[j] = f[j] - j_first;
        std::int64_t slot = (k[1] - image_.k1_min) * image_.cols + (k[2] - image_.k2_min);
        std::int64_t index = base_ + x * sx + qo * so + j_first * sj;
        // Depth numerator w x + a1 y + a2 z + c, all terms >= 0 in the normalized frame.
        std::int64_t numerator = w_ * x + ao * qo + aj * j_first + c_;
        if constexpr (std::is_void_v<Acc> && !Verify) {
          // Blocks of kBlock voxels along the run; an empty block is skipped as a whole.
          for (std::int64_t q0 = j_first; q0 <= j_last; q0 += kBlock) {
            const std::int64_t len = std::min(kBlock, j_last - q0 + 1);
            const std::int64_t low = sj > 0 ? index : index - (len - 1);  // lowest address
            if (block_.any(voxels_ + low, len)) {
              std::int64_t i = index, sl = slot, num = numerator;
              for (std::int64_t m = 0; m < len; ++m, i += sj, sl -= slot_per[j], num += aj) {
                const T v = voxels_[i];
                if (is_object_(v)) record_first(static_cast<std::size_t>(sl), num, x, v);
              }
            }
            index += len * sj;
            slot -= len * slot_per[j];
            numerator += len * aj;
          }
          continue;
        }
        for (std::int64_t qj = j_first; qj <= j_last; ++qj) {
          visit(index);
          const T v = voxels_[index];
          if constexpr (std::is_void_v<Acc>) {
            if (is_object_(v)) record(static_cast<std::size_t>(slot), numerator / w_, x, v);
          } else {
            project(static_cast<std::size_t>(slot), numerator, x, v);
          }
          index += sj;
          slot -= slot_per[j];
          numerator += aj;
        }
      }
    }
    return tested;
  }

  // Original axis 0 is the major axis: runs along x for fixed (y, z).
  std::uint64_t scan_major_inner() {
    const std::int64_t a1 = a_[1], a2 = a_[2];
    const std::int64_t X = ext_[0];
    const std::int64_t sx = step_[0], sy = step_[1], sz = step_[2];
    std::uint64_t tested = 0;
    // z outer, y inner: consecutive runs are one row of the volume apart in memory (z is the
    // original axis of largest stride). Either order feeds each ray front to back: along a ray
    // x grows and y, z never decrease.
    const std::int64_t z_first = std::max<std::int64_t>(0, view_.F2(0) - (tile_.c1 - 1));
    const std::int64_t z_last = std::min<std::int64_t>(ext_[2] - 1, view_.F2(X - 1) - tile_.c0);
    for (std::int64_t z = z_first; z <= z_last; ++z) {
      const XInterval rz = fr_x_interval(a2, c_, w_, z + tile_.c0, z + tile_.c1 - 1, X);
      if (rz.first > rz.last) continue;
      const std::int64_t y_first = std::max<std::int64_t>(0, view_.F1(rz.first) - (tile_.r1 - 1));
      const std::int64_t y_last = std::min<std::int64_t>(ext_[1] - 1, view_.F1(rz.last) - tile_.r0);
      for (std::int64_t y = y_first; y <= y_last; ++y) {
        const XInterval ry = fr_x_interval(a1, c_, w_, y + tile_.r0, y + tile_.r1 - 1, X);
        const std::int64_t x0 = std::max(ry.first, rz.first), x1 = std::min(ry.last, rz.last);
        if (x0 > x1) continue;
        tested += static_cast<std::uint64_t>(x1 - x0 + 1);
        // The FR walk of §2 along x with y, z fixed: the ray index moves instead of the voxel.
        std::int64_t r1 = floor_mod(a1 * x0 + c_, w_), r2 = floor_mod(a2 * x0 + c_, w_);
        const std::int64_t k1 = view_.F1(x0) - y, k2 = view_.F2(x0) - z;
        std::int64_t slot = (k1 - image_.k1_min) * image_.cols + (k2 - image_.k2_min);
        std::int64_t index = base_ + x0 * sx + y * sy + z * sz;
        const std::int64_t depth_offset = (a1 * y + a2 * z + c_) / w_;
        std::int64_t numerator = w_ * x0 + a1 * y + a2 * z + c_;  // projections only
        if constexpr (std::is_void_v<Acc> && !Verify) {
          for (std::int64_t xb = x0; xb <= x1; xb += kBlock) {
            const std::int64_t len = std::min(kBlock, x1 - xb + 1);
            const std::int64_t low = sx > 0 ? index : index - (len - 1);
            if (block_.any(voxels_ + low, len)) {
              for (std::int64_t x = xb; x < xb + len; ++x) {
                const T v = voxels_[index];
                if (is_object_(v) && image_.depth[static_cast<std::size_t>(slot)] < 0) {
                  record(static_cast<std::size_t>(slot), x + depth_offset, x, v);
                }
                index += sx;
                if (fr_carry(r1, a1, w_)) slot += image_.cols;
                if (fr_carry(r2, a2, w_)) slot += 1;
              }
              continue;
            }
            // The FR walk of len steps at once: remainders r + a len, carries by one division.
            index += len * sx;
            r1 += a1 * len;
            slot += (r1 / w_) * image_.cols;
            r1 %= w_;
            r2 += a2 * len;
            slot += r2 / w_;
            r2 %= w_;
          }
          continue;
        }
        for (std::int64_t x = x0; x <= x1; ++x, numerator += w_) {
          visit(index);
          const T v = voxels_[index];
          if constexpr (std::is_void_v<Acc>) {
            if (is_object_(v)) record(static_cast<std::size_t>(slot), x + depth_offset, x, v);
          } else {
            project(static_cast<std::size_t>(slot), numerator, x, v);
          }
          index += sx;
          if (fr_carry(r1, a1, w_)) slot += image_.cols;
          if (fr_carry(r2, a2, w_)) slot += 1;
        }
      }
    }
    return tested;
  }

  const View& view_;
  const Tile& tile_;
  const T* voxels_;
  const ThresholdTest<T> is_object_;
  const BlockTest<T> block_{is_object_};
  RayImage& image_;
  VisitCounts* visits_;
  const ProjectionSetup setup_;
  std::int64_t step_[3];  // index step for +1 along normalized x, y, z
  std::int64_t base_;     // index of normalized voxel (0, 0, 0)
  std::int64_t w_, a_[3] = {0, 0, 0}, c_;
  std::int64_t ext_[3];
};

template <class T, bool Verify, class Acc = void>
void scan_tile(const KernelInput& in, const Tile& tile, const T* voxels, FrameBuffers& out,
               Counters& counters) {
  TileScan<T, Verify, Acc> scan(in, tile, voxels, out);
  counters.voxels_tested += scan.scan();
  // Ray counters as fr_ray keeps them. Crossing: ray (k1, k2) meets the volume iff some x in
  // [0, X - 1] has F1(x) - k1 in [0, Y - 1] and F2(x) - k2 in [0, Z - 1] (ray_span non-empty).
  // For a k1 row the first condition holds on one x interval [xa, xb]; F2 is non-decreasing by
  // steps of 0 or 1 (a2 <= w), so the k2 of the row's crossing rays are one interval,
  // [F2(xa) - (Z - 1), F2(xb)]. Hits: the rays the scan left a hit in.
  const View& view = in.view;
  const RayImage& image = *out.rays;
  const std::int64_t cols = tile.c1 - tile.c0;
  for (std::int64_t k1 = tile.r0; k1 < tile.r1; ++k1) {
    counters.rays_rectangle += static_cast<std::uint64_t>(cols);
    const XInterval xs =
        fr_x_interval(view.a1(), view.c(), view.w(), k1, k1 + view.Y() - 1, view.X());
    if (xs.first <= xs.last) {
      const std::int64_t lo = std::max(tile.c0, view.F2(xs.first) - (view.Z() - 1));
      const std::int64_t hi = std::min(tile.c1 - 1, view.F2(xs.last));
      if (lo <= hi) counters.rays_crossing += static_cast<std::uint64_t>(hi - lo + 1);
    }
    std::uint64_t hits = 0;
    const std::size_t row = image.at(k1, tile.c0);
    if (image.sum.empty() && image.accum.empty() && image.rgba.empty()) {
      for (std::int64_t i = 0; i < cols; ++i)
        hits += image.depth[row + static_cast<std::size_t>(i)] >= 0 ? 1 : 0;
    } else {
      for (std::int64_t i = 0; i < cols; ++i)
        hits += projected_hit(image, row + static_cast<std::size_t>(i)) ? 1 : 0;
    }
    counters.rays_hit += hits;
  }
}

void run(const KernelInput& in, const Tile& tile, FrameBuffers& out, Counters& counters) {
  with_voxels(in.volume, [&](const auto* voxels) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(voxels)>>;
    if (in.params.projection != Projection::first_hit) {
      with_projection<T>(in.params, [&](auto acc) {
        using Acc = decltype(acc);
        if (out.visits != nullptr) {
          scan_tile<T, true, Acc>(in, tile, voxels, out, counters);
        } else {
          scan_tile<T, false, Acc>(in, tile, voxels, out, counters);
        }
      });
      return;
    }
    if (out.visits != nullptr) {
      scan_tile<T, true>(in, tile, voxels, out, counters);
    } else {
      scan_tile<T, false>(in, tile, voxels, out, counters);
    }
  });
}

}  // namespace

KernelInfo full_scan_kernel() {
  KernelInfo k{"full_scan",
               "scans every voxel once, keeps per FR ray the minimal naive depth",
               "Salam-Nehlig-Andres 1999 s5 ('volume'); fr-lines.md s2-3",
               /*integer_only=*/true,
               /*exactly_once=*/true,
               IndexSpace::rays,
               /*computes_normals=*/false,
               &run};
  k.honours_early_termination = false;  // it always scans everything
  k.projections = kAllProjections;      // composite ignores voxels past the opacity threshold
  k.reference = "fr_ray";               // the walk, an independent traversal of the same rays
  return k;
}

}  // namespace drc
