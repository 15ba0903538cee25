#include "harness/core/slice_layout.hpp"

#include <fmt/format.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "harness/core/fr_walk.hpp"

namespace drc {

DepthTables::DepthTables(const View& view) : w(view.w()) {
  const auto fill = [&](std::int64_t a, std::int64_t start, std::int64_t count,
                        std::vector<std::int64_t>& q, std::vector<std::int64_t>& r) {
    q.resize(static_cast<std::size_t>(count));
    r.resize(static_cast<std::size_t>(count));
    std::int64_t qi = floor_div(start, w), ri = floor_mod(start, w);
    for (std::size_t i = 0; i < q.size(); ++i) {
      q[i] = qi;
      r[i] = ri;
      if (fr_carry(ri, a, w)) ++qi;  // a <= w: at most one carry per step
    }
  };
  fill(view.a1(), view.c(), view.Y(), qy, ry);
  fill(view.a2(), 0, view.Z(), qz, rz);
}

namespace {

// out[x][yr][zr] = in[denormalize(x, Y-1-yr, Z-1-zr)]. The original's contiguous axis is x when
// the major axis is 0, else y (Y is then original axis 0); the copy's is zr. So the copy is a 2D
// transpose per plane (of constant yr, or constant x), done in 64 x 64 blocks through a buffer in
// L1: 64 contiguous runs of the original are read whole, then 64 contiguous runs of the copy are
// written whole. Rows a power-of-two stride apart map to one cache set; touching each line once
// and completely keeps that from thrashing (a direct strided copy ran 30x slower at 512^3).
template <class T>
void transpose(const T* in, T* out, const View& view) {
  const Dims& n = view.dims();
  const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
  const auto& ax = view.axes();
  const auto& sg = view.signs();
  std::int64_t step[3];  // index step in `in` per +1 of x, y, z (normalized)
  for (int i = 0; i < 3; ++i) step[i] = sg[ax[i]] * stride[ax[i]];
  const IVec3 o = view.denormalize({0, 0, 0});
  const std::int64_t X = view.X(), Y = view.Y(), Z = view.Z();
  // Index in `in` of (x, yr, zr) = origin + x*ix + yr*iy + zr*iz; in `out`: (x*Y + yr)*Z + zr.
  const std::int64_t origin =
      o[0] + n[0] * (o[1] + n[1] * o[2]) + (Y - 1) * step[1] + (Z - 1) * step[2];
  const std::int64_t ix = step[0], iy = -step[1], iz = -step[2];
  const bool x_inner = ax[0] == 0;
  // Inner axis a (x or yr, contiguous in `in`), plane axis p (the other of x, yr).
  const std::int64_t A = x_inner ? X : Y, P = x_inner ? Y : X;
  const std::int64_t in_a = x_inner ? ix : iy, in_p = x_inner ? iy : ix;
  const std::int64_t out_a = x_inner ? Y * Z : Z, out_p = x_inner ? Z : Y * Z;
  constexpr std::int64_t B = 64;
  using Range = tbb::blocked_range2d<std::int64_t>;
  tbb::parallel_for(Range(0, P, 1, 0, (Z + B - 1) / B, 1), [&](const Range& r) {
    for (std::int64_t p = r.rows().begin(); p < r.rows().end(); ++p) {
      for (std::int64_t bz = r.cols().begin(); bz < r.cols().end(); ++bz) {
        const std::int64_t z0 = bz * B, z1 = std::min(Z, z0 + B);
        for (std::int64_t a0 = 0; a0 < A; a0 += B) {
          const std::int64_t a1 = std::min(A, a0 + B);
          T block[B][B];  // [zr - z0][a - a0]
          for (std::int64_t zr = z0; zr < z1; ++zr) {
            const T* src = in + (origin + p * in_p + zr * iz);
            T* row = block[zr - z0];
            // in_a is +1 or -1 (a mirrored axis): two loops with constant strides vectorize.
            if (in_a == 1) {
              for (std::int64_t a = a0; a < a1; ++a) row[a - a0] = src[a];
            } else {
              for (std::int64_t a = a0; a < a1; ++a) row[a - a0] = src[-a];
            }
          }
          for (std::int64_t a = a0; a < a1; ++a) {
            T* dst = out + (p * out_p + a * out_a);
            for (std::int64_t zr = z0; zr < z1; ++zr) dst[zr] = block[zr - z0][a - a0];
          }
        }
      }
    }
  });
}

// The larger of two voxel values as the "voxel >= threshold" test needs it: NaN never wins.
template <class T>
T max_value(T a, T b) {
  if constexpr (std::is_floating_point_v<T>) {
    return b > a ? b : a;  // a NaN b loses; a NaN a (only the -inf start) is never stored
  } else {
    return std::max(a, b);
  }
}

template <class T>
constexpr T lowest_value() {
  if constexpr (std::is_floating_point_v<T>) return -std::numeric_limits<T>::infinity();
  return std::numeric_limits<T>::lowest();
}

// The max grid of the copy: one parallel pass over slabs of kBrickX slices. Each slab owns its
// bricks and slice maxima; its yr and zr maxima go to per-slab rows reduced afterwards.
template <class T>
void build_max_grid(const T* copy, std::int64_t X, std::int64_t Y, std::int64_t Z, std::int64_t nbx,
                    std::int64_t nby, std::int64_t nbz, MaxGrid<T>& g) {
  constexpr std::int64_t Bx = SliceLayout::kBrickX, By = SliceLayout::kBrickY,
                         Bz = SliceLayout::kBrickZ, pad = SliceLayout::kGridPadding;
  const T low = lowest_value<T>();
  g.bricks.assign(static_cast<std::size_t>(nbx * nby * nbz + pad), low);
  g.slice.assign(static_cast<std::size_t>(X + pad), low);
  g.row.assign(static_cast<std::size_t>(Y + pad), low);
  g.column.assign(static_cast<std::size_t>(Z + pad), low);
  std::vector<T> slab_row(static_cast<std::size_t>(nbx * Y), low);
  std::vector<T> slab_column(static_cast<std::size_t>(nbx * Z), low);
  tbb::parallel_for(std::int64_t{0}, nbx, [&](std::int64_t bx) {
    T* rows = slab_row.data() + bx * Y;
    T* columns = slab_column.data() + bx * Z;
    for (std::int64_t x = bx * Bx; x < std::min(X, (bx + 1) * Bx); ++x) {
      T slice_max = low;
      for (std::int64_t yr = 0; yr < Y; ++yr) {
        const T* e = copy + (x * Y + yr) * Z;
        T* brick = g.bricks.data() + (bx * nby + yr / By) * nbz;
        T row_max = low;
        const std::int64_t full = Z / Bz;  // whole bricks: a fixed trip count the compiler unrolls
        // m: this row's part of the brick (the brick also holds other rows and slices).
        for (std::int64_t b = 0; b < full; ++b) {
          T m = low;
          for (std::int64_t k = 0; k < Bz; ++k) m = max_value(m, e[b * Bz + k]);
          brick[b] = max_value(brick[b], m);
          row_max = max_value(row_max, m);
        }
        for (std::int64_t b = full; b < nbz; ++b) {
          T m = low;
          for (std::int64_t zr = b * Bz; zr < Z; ++zr) m = max_value(m, e[zr]);
          brick[b] = max_value(brick[b], m);
          row_max = max_value(row_max, m);
        }
        for (std::int64_t zr = 0; zr < Z; ++zr) columns[zr] = max_value(columns[zr], e[zr]);
        rows[yr] = max_value(rows[yr], row_max);
        slice_max = max_value(slice_max, row_max);
      }
      g.slice[static_cast<std::size_t>(x)] = slice_max;
    }
  });
  for (std::int64_t bx = 0; bx < nbx; ++bx) {
    for (std::int64_t yr = 0; yr < Y; ++yr) {
      g.row[static_cast<std::size_t>(yr)] = max_value(
          g.row[static_cast<std::size_t>(yr)], slab_row[static_cast<std::size_t>(bx * Y + yr)]);
    }
    for (std::int64_t zr = 0; zr < Z; ++zr) {
      g.column[static_cast<std::size_t>(zr)] =
          max_value(g.column[static_cast<std::size_t>(zr)],
                    slab_column[static_cast<std::size_t>(bx * Z + zr)]);
    }
  }
}

// Storage for the copy (uninitialized; the transpose writes every element). Copies of 4 MiB and
// more are 2 MiB aligned and advised into transparent huge pages.
void* allocate_copy(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t align = bytes >= 2 * kHuge ? kHuge : 64;
  const std::size_t rounded = (bytes + align - 1) / align * align;
  void* p = std::aligned_alloc(align, rounded);
  if (p == nullptr) throw std::bad_alloc();
#if defined(__linux__)
  if (align == kHuge) madvise(p, rounded, MADV_HUGEPAGE);  // a hint; ignored where unsupported
#endif
  return p;
}

}  // namespace

void SliceLayout::Free::operator()(void* p) const {
  std::free(p);
}

SliceLayout::SliceLayout(const Volume& volume, const View& view, bool with_max_grid)
    : dims_(view.dims()),
      axes_(view.axes()),
      signs_(view.signs()),
      line_{view.w(), view.a1(), view.a2()},
      ext_{view.X(), view.Y(), view.Z()},
      dtype_(volume.dtype()),
      with_max_grid_(with_max_grid),
      tables_(view) {
  if (volume.dims() != view.dims()) {
    throw std::invalid_argument(fmt::format(
        "slice layout: volume dims {}x{}x{} differ from the view's {}x{}x{}", volume.dims()[0],
        volume.dims()[1], volume.dims()[2], dims_[0], dims_[1], dims_[2]));
  }
  const auto count = static_cast<std::size_t>(volume.voxel_count() + kPadding);
  with_voxels(volume, [&](const auto* in) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(in)>>;
    std::unique_ptr<T[], Free> buffer(static_cast<T*>(allocate_copy(count * sizeof(T))));
    std::fill(buffer.get() + volume.voxel_count(), buffer.get() + count, T{});
    transpose(in, buffer.get(), view);
    if (with_max_grid) {
      if constexpr (std::is_same_v<T, std::uint8_t>) {
        build_max_grid(buffer.get(), X(), Y(), Z(), bricks_x(), bricks_y(), bricks_z(), grid_u8_);
      }
      if constexpr (std::is_same_v<T, std::uint16_t>) {
        build_max_grid(buffer.get(), X(), Y(), Z(), bricks_x(), bricks_y(), bricks_z(), grid_u16_);
      }
      if constexpr (std::is_same_v<T, float>) {
        build_max_grid(buffer.get(), X(), Y(), Z(), bricks_x(), bricks_y(), bricks_z(), grid_f32_);
      }
    }
    if constexpr (std::is_same_v<T, std::uint8_t>) u8_ = std::move(buffer);
    if constexpr (std::is_same_v<T, std::uint16_t>) u16_ = std::move(buffer);
    if constexpr (std::is_same_v<T, float>) f32_ = std::move(buffer);
  });
}

bool SliceLayout::layout_matches(const View& view, DType dtype) const {
  return dtype == dtype_ && view.dims() == dims_ && view.axes() == axes_ && view.signs() == signs_;
}

bool SliceLayout::tables_match(const View& view) const {
  return line_ == IVec3{view.w(), view.a1(), view.a2()} && view.Y() == ext_[1] &&
         view.Z() == ext_[2];
}

}  // namespace drc
