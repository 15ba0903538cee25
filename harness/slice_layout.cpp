#include "harness/slice_layout.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>
#include <stdexcept>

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
      ri += a;  // a <= w: at most one carry per step
      if (ri >= w) {
        ri -= w;
        ++qi;
      }
    }
  };
  fill(view.a1(), view.c(), view.Y(), qy, ry);
  fill(view.a2(), 0, view.Z(), qz, rz);
}

namespace {

// out[x][yr][zr] = in[denormalize(x, Y-1-yr, Z-1-zr)], in cubic blocks so that both the reads
// (strided in the original order) and the writes stay within a few cache lines per block.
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
  // Index in `in` of (x, yr, zr) = origin + x*step[0] - yr*step[1] - zr*step[2].
  const std::int64_t origin =
      o[0] + n[0] * (o[1] + n[1] * o[2]) + (Y - 1) * step[1] + (Z - 1) * step[2];
  constexpr std::int64_t B = 32;
  // The original's fastest axis is x (major axis 0) or y: iterate it in the middle loop so the
  // cache lines a block reads are reused while they are hot.
  const bool x_fastest = ax[0] == 0;
  using Range = tbb::blocked_range2d<std::int64_t>;
  tbb::parallel_for(Range(0, (X + B - 1) / B, 1, 0, (Y + B - 1) / B, 1), [&](const Range& r) {
    for (std::int64_t bx = r.rows().begin(); bx < r.rows().end(); ++bx) {
      for (std::int64_t by = r.cols().begin(); by < r.cols().end(); ++by) {
        const std::int64_t x0 = bx * B, x1 = std::min(X, x0 + B);
        const std::int64_t y0 = by * B, y1 = std::min(Y, y0 + B);
        for (std::int64_t z0 = 0; z0 < Z; z0 += B) {
          const std::int64_t z1 = std::min(Z, z0 + B);
          auto row = [&](std::int64_t x, std::int64_t yr) {
            T* dst = out + (x * Y + yr) * Z;
            const std::int64_t src = origin + x * step[0] - yr * step[1];
            for (std::int64_t zr = z0; zr < z1; ++zr) dst[zr] = in[src - zr * step[2]];
          };
          if (x_fastest) {
            for (std::int64_t yr = y0; yr < y1; ++yr)
              for (std::int64_t x = x0; x < x1; ++x) row(x, yr);
          } else {
            for (std::int64_t x = x0; x < x1; ++x)
              for (std::int64_t yr = y0; yr < y1; ++yr) row(x, yr);
          }
        }
      }
    }
  });
}

}  // namespace

SliceLayout::SliceLayout(const Volume& volume, const View& view)
    : dims_(view.dims()),
      axes_(view.axes()),
      signs_(view.signs()),
      line_{view.w(), view.a1(), view.a2()},
      ext_{view.X(), view.Y(), view.Z()},
      dtype_(volume.dtype()),
      tables_(view) {
  if (volume.dims() != view.dims()) {
    throw std::invalid_argument(fmt::format(
        "slice layout: volume dims {}x{}x{} differ from the view's {}x{}x{}", volume.dims()[0],
        volume.dims()[1], volume.dims()[2], dims_[0], dims_[1], dims_[2]));
  }
  const auto count = static_cast<std::size_t>(volume.voxel_count() + kPadding);
  with_voxels(volume, [&](const auto* in) {
    using T = std::remove_cv_t<std::remove_pointer_t<decltype(in)>>;
    auto buffer = std::make_unique_for_overwrite<T[]>(count);
    std::fill(buffer.get() + volume.voxel_count(), buffer.get() + count, T{});
    transpose(in, buffer.get(), view);
    if constexpr (std::is_same_v<T, std::uint8_t>) u8_ = std::move(buffer);
    if constexpr (std::is_same_v<T, std::uint16_t>) u16_ = std::move(buffer);
    if constexpr (std::is_same_v<T, float>) f32_ = std::move(buffer);
  });
}

bool SliceLayout::layout_matches(const View& view, DType dtype) const {
  return dtype == dtype_ && view.dims() == dims_ && view.axes() == axes_ &&
         view.signs() == signs_;
}

bool SliceLayout::tables_match(const View& view) const {
  return line_ == IVec3{view.w(), view.a1(), view.a2()} && view.Y() == ext_[1] &&
         view.Z() == ext_[2];
}

}  // namespace drc
