// The slice-contiguous copy of a volume for one view (fr-lines.md §4): the voxels re-laid out in
// the view's normalized frame so that every slice x is one contiguous block and, inside it, the
// voxels of the rays (k1, k2) are in ray-image order.
//
// Element (x, yr, zr) of the copy, at index x*Y*Z + yr*Z + zr, is the voxel of normalized
// coordinates (x, y, z) = (x, Y-1-yr, Z-1-zr). Since ray (k1, k2) sits at y = F1(x) - k1,
// z = F2(x) - k2, the ray's voxel in slice x is at yr = k1 + Y-1-F1(x), zr = k2 + Z-1-F2(x):
// slice x is the ray image's window k1 in [F1(x)-Y+1, F1(x)], k2 in [F2(x)-Z+1, F2(x)], read row
// by row, k2 fastest. Reversing y and z folds the integer shift of §4 into the copy and makes a
// row of constant k1 contiguous in k2 whatever the major axis and signs.
//
// The copy also keeps a max grid for empty-space skipping (threshold-independent, so one layout
// serves every threshold): the maximum of each brick of kBrickX x kBrickY x kBrickZ elements
// (x, yr, zr), and the maximum of each slice x, each yr and each zr over the whole copy, whose
// entries >= a threshold give the exact occupied bounding box. Float maxima ignore NaN (a NaN
// voxel is never object): an all-NaN brick holds -inf.
//
// The copy also keeps the per-view depth tables (the naive depth of §3 split into a y part and a
// z part, see DepthTables) so a kernel computes a hit's depth without a division.
// Cost of building: one pass over the volume, blocked 3D transpose, parallel over oneTBB.
#pragma once
#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>

#include "harness/core/view.hpp"
#include "harness/core/volume.hpp"

namespace drc {

/// The naive depth of §3 without a division: for y in [0, Y) and z in [0, Z),
///   a1*y + c = qy[y]*w + ry[y]  and  a2*z = qz[z]*w + rz[z]  with remainders in [0, w), so
///   depth(x, y, z) = x + qy[y] + qz[z] + (ry[y] + rz[z] >= w ? 1 : 0).
/// Built by the incremental walk of §2 (one add and compare per entry, a1, a2 <= w).
struct DepthTables {
  std::int64_t w = 1;
  std::vector<std::int64_t> qy, ry, qz, rz;

  DepthTables() = default;
  explicit DepthTables(const View& view);
  std::int64_t depth(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const std::size_t iy = static_cast<std::size_t>(y), iz = static_cast<std::size_t>(z);
    return x + qy[iy] + qz[iz] + (ry[iy] + rz[iz] >= w ? 1 : 0);
  }
};

/// Maxima of one voxel type (see above); every array is followed by kGridPadding entries of the
/// type's lowest value so 64-lane compares may read past its end.
template <class T>
struct MaxGrid {
  std::vector<T> bricks;  // [bx][by][bz], bz fastest: nbx x nby x nbz
  std::vector<T> slice;   // [x]
  std::vector<T> row;     // [yr]
  std::vector<T> column;  // [zr]
};

class SliceLayout {
 public:
  /// Brick of the max grid, in elements along x, yr, zr of the copy. Short in x and yr (a ray
  /// enters an occupied brick at most a few slices before its hit), longer along the contiguous
  /// zr so one 64-lane compare of the grid covers 512 rays of a row.
  static constexpr std::int64_t kBrickX = 4, kBrickY = 4, kBrickZ = 8;
  static constexpr std::int64_t kGridPadding = 64;

  /// Reads past the end of the last row that vector loops may make: that many elements of
  /// padding (zero) follow the copy, so a 64-lane load starting inside it stays inside it.
  static constexpr std::int64_t kPadding = 64;

  /// Builds the copy of `volume` for `view` (same dims required; throws std::invalid_argument).
  /// Without `with_max_grid` the max grid is left empty (max_grid() then holds empty arrays): for
  /// kernels that read only the copy (fr_bits binarizes it), half the build time.
  SliceLayout(const Volume& volume, const View& view, bool with_max_grid = true);

  /// True if this copy was built for a view with the same dims, axes and signs (the only things
  /// the layout depends on) and a volume of this voxel type. The depth tables also depend on
  /// w, a1, a2: `tables_match` says whether they can be used for `view`.
  bool layout_matches(const View& view, DType dtype) const;
  bool tables_match(const View& view) const;
  bool has_max_grid() const { return with_max_grid_; }

  DType dtype() const { return dtype_; }
  std::int64_t X() const { return ext_[0]; }
  std::int64_t Y() const { return ext_[1]; }
  std::int64_t Z() const { return ext_[2]; }
  const DepthTables& depth_tables() const { return tables_; }
  /// Bricks along x, yr, zr: ceil(X / kBrickX) etc.
  std::int64_t bricks_x() const { return (ext_[0] + kBrickX - 1) / kBrickX; }
  std::int64_t bricks_y() const { return (ext_[1] + kBrickY - 1) / kBrickY; }
  std::int64_t bricks_z() const { return (ext_[2] + kBrickZ - 1) / kBrickZ; }
  template <class T>
  const MaxGrid<T>& max_grid() const {
    if constexpr (std::is_same_v<T, std::uint8_t>) return grid_u8_;
    if constexpr (std::is_same_v<T, std::uint16_t>) return grid_u16_;
    if constexpr (std::is_same_v<T, float>) return grid_f32_;
  }

  /// Typed elements (x*Y*Z + yr*Z + zr), followed by kPadding zero elements.
  template <class T>
  const T* data() const {
    if constexpr (std::is_same_v<T, std::uint8_t>) return u8_.get();
    if constexpr (std::is_same_v<T, std::uint16_t>) return u16_.get();
    if constexpr (std::is_same_v<T, float>) return f32_.get();
  }

 private:
  Dims dims_{};
  std::array<int, 3> axes_{}, signs_{};
  IVec3 line_{};  // (w, a1, a2) the depth tables were built for
  std::array<std::int64_t, 3> ext_{};
  DType dtype_ = DType::u8;
  bool with_max_grid_ = true;
  DepthTables tables_;
  struct Free {
    void operator()(void* p) const;
  };
  // Large copies are 2 MiB aligned and advised to use huge pages (Linux): a tile reads a window of
  // every slice, so 4 KiB pages would cost a TLB miss per few rows.
  std::unique_ptr<std::uint8_t[], Free> u8_;
  std::unique_ptr<std::uint16_t[], Free> u16_;
  std::unique_ptr<float[], Free> f32_;
  MaxGrid<std::uint8_t> grid_u8_;
  MaxGrid<std::uint16_t> grid_u16_;
  MaxGrid<float> grid_f32_;
};

}  // namespace drc
