// View set-up of the Figueiredo–Reveillès parallel rays (fr-lines.md §1–3).
//
// A View fixes, for a volume of dims n and an integer direction of travel d, the normalized
// frame (major axis M, the two others Y and Z, signs), the line parameters w, a1, a2, c, the
// rectangle of ray indices (k1, k2), and answers in O(1) 64-bit integer arithmetic: the span of a
// ray inside the volume, the ray and the depth of any voxel.
//
// Voxel spacing: the grid lives in index space (voxel p at integer p), the world in physical units
// (voxel p at (s0 p0, s1 p1, s2 p2)). The FR rays are exact lines of the grid along the integer
// direction d; in the world they are parallel lines along S d (S = diag(spacing)). Everything a
// viewer measures (the unit direction of travel, continuous depth, the bounding sphere, the screen
// of screen.hpp) is in world units; nothing of the ray arithmetic changes. A world direction u
// becomes the grid direction S^-1 u before quantization (world_to_grid_direction). With unit
// spacing every world quantity is bit for bit the grid one.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "harness/core/int_math.hpp"

namespace drc {

using Dims = std::array<std::int64_t, 3>;
using IVec3 = std::array<std::int64_t, 3>;
using Vec3 = std::array<double, 3>;

/// The part of one ray inside the volume, in the normalized major coordinate x.
struct RaySpan {
  std::int64_t entry = 0;
  std::int64_t exit = -1;  // inclusive
  bool empty() const { return entry > exit; }
  std::int64_t length() const { return empty() ? 0 : exit - entry + 1; }
};

/// Largest |component| accepted for a direction, and the bound on set-up magnitudes: every product
/// the set-up forms (a*x, k*w, the depth numerator) stays below 2^62, so int64 never overflows.
inline constexpr std::int64_t kMaxSetupMagnitude = std::int64_t{1} << 62;

class View {
 public:
  /// Throws std::invalid_argument with a readable message for a zero direction, non-positive
  /// dims, or a direction/dims pair whose set-up products could overflow 64 bits.
  View(const Dims& dims, const IVec3& direction, const Vec3& spacing = {1, 1, 1});

  const Dims& dims() const { return dims_; }
  const IVec3& direction() const { return d_; }
  int major() const { return axis_[0]; }
  /// axis_[0] = M, axis_[1] = Y, axis_[2] = Z (original axis indices).
  const std::array<int, 3>& axes() const { return axis_; }
  const std::array<int, 3>& signs() const { return sign_; }

  std::int64_t w() const { return w_; }
  std::int64_t a1() const { return a1_; }
  std::int64_t a2() const { return a2_; }
  std::int64_t c() const { return c_; }
  /// Dims along the normalized axes x, y, z.
  std::int64_t X() const { return ext_[0]; }
  std::int64_t Y() const { return ext_[1]; }
  std::int64_t Z() const { return ext_[2]; }

  std::int64_t F1(std::int64_t x) const { return floor_div(a1_ * x + c_, w_); }
  std::int64_t F2(std::int64_t x) const { return floor_div(a2_ * x + c_, w_); }

  std::int64_t k1_min() const { return k1_min_; }
  std::int64_t k1_max() const { return k1_max_; }
  std::int64_t k2_min() const { return k2_min_; }
  std::int64_t k2_max() const { return k2_max_; }
  std::int64_t k1_count() const { return k1_max_ - k1_min_ + 1; }
  std::int64_t k2_count() const { return k2_max_ - k2_min_ + 1; }
  std::int64_t ray_count() const { return k1_count() * k2_count(); }

  /// The span of ray (k1, k2) inside the volume: entry is the max of the two projections'
  /// entries (fr-lines.md errata), exit the min of their exits.
  RaySpan ray_span(std::int64_t k1, std::int64_t k2) const;

  /// Normalized coordinates q of an original voxel p, and back (the map is an involution).
  IVec3 normalize(const IVec3& p) const;
  IVec3 denormalize(const IVec3& q) const;

  /// The ray (k1, k2) through normalized voxel q = (x, y, z).
  std::array<std::int64_t, 2> ray_of(const IVec3& q) const {
    return {F1(q[0]) - q[1], F2(q[0]) - q[2]};
  }
  /// The discrete depth of normalized voxel q (§3): strictly increasing along every ray.
  std::int64_t naive_depth(const IVec3& q) const {
    return floor_div(w_ * q[0] + a1_ * q[1] + a2_ * q[2] + c_, w_);
  }
  /// Voxel of ray (k1, k2) at normalized major coordinate x.
  IVec3 voxel_at(std::int64_t k1, std::int64_t k2, std::int64_t x) const {
    return {x, F1(x) - k1, F2(x) - k2};
  }

  /// Unit direction of travel in the grid (original frame, index units): what kernels march.
  Vec3 unit_direction() const { return unit_; }
  /// Voxel size along x, y, z (world units per index step; all > 0).
  const Vec3& spacing() const { return spacing_; }
  /// True when the three spacings are 1 (the world is the grid).
  bool unit_spacing() const { return spacing_[0] == 1 && spacing_[1] == 1 && spacing_[2] == 1; }
  /// Unit direction of travel in the world: S d / |S d|. Equals unit_direction() for unit spacing.
  Vec3 world_direction() const { return world_unit_; }
  /// World distance covered per unit of grid distance along the rays: |S d| / |d| (1 for unit
  /// spacing). A pixel kernel's ray parameter t (grid units along unit_direction()) times this is
  /// its continuous depth.
  double depth_scale() const { return depth_scale_; }
  /// Grid point (index units) to world point and back.
  Vec3 to_world(const Vec3& p) const {
    return {p[0] * spacing_[0], p[1] * spacing_[1], p[2] * spacing_[2]};
  }
  Vec3 to_grid(const Vec3& p) const {
    return {p[0] / spacing_[0], p[1] / spacing_[1], p[2] / spacing_[2]};
  }
  /// Continuous depth of an original-frame grid point: world distance along the world direction
  /// from the near plane of the volume's world bounding sphere (centre at the volume centre,
  /// radius bounding_radius()), so every point of the volume has depth >= 0. Every kernel reports
  /// depth in this one convention; -1 marks a miss.
  double continuous_depth(const Vec3& p) const;
  /// Centre of the volume, grid coordinates.
  Vec3 volume_center() const;
  /// Radius of the volume's bounding sphere in world units: half the diagonal of the box of
  /// n_i * s_i.
  double bounding_radius() const;

  std::string describe() const;

 private:
  Dims dims_;
  IVec3 d_;
  std::array<int, 3> axis_{};
  std::array<int, 3> sign_{};
  std::array<std::int64_t, 3> ext_{};
  std::int64_t w_ = 0, a1_ = 0, a2_ = 0, c_ = 0;
  std::int64_t k1_min_ = 0, k1_max_ = 0, k2_min_ = 0, k2_max_ = 0;
  Vec3 unit_{};
  Vec3 spacing_{1, 1, 1};
  Vec3 world_unit_{};
  double depth_scale_ = 1.0;
};

/// Linear index of the normalized voxel (x, y, z) = origin + x*sx + y*sy + z*sz in a volume
/// stored x fastest: the view's mirrors fold into signed strides.
struct Addressing {
  std::int64_t origin, sx, sy, sz;
};
/// The addressing of the original volume in the view's normalized frame.
Addressing original_addressing(const View& view);

/// Integer direction from a float direction u with precision S: d_i = round(S * u_i / max|u_j|).
IVec3 quantize_direction(const Vec3& u, std::int64_t precision);

/// Grid direction of a world direction u for a grid of the given spacing: S^-1 u (§5's
/// quantization is then per axis: quantize_direction of the result).
Vec3 world_to_grid_direction(const Vec3& u, const Vec3& spacing);

/// The integer grid direction of a world direction: quantize_direction(S^-1 u, precision). An
/// integer world direction on an isotropic grid (s0 = s1 = s2) is kept as it is.
IVec3 grid_direction(const Vec3& world, const Vec3& spacing, std::int64_t precision);
IVec3 grid_direction(const IVec3& world, const Vec3& spacing, std::int64_t precision);

/// Throws std::invalid_argument unless the three spacings are finite and > 0.
void check_spacing(const Vec3& spacing);
/// Parses "SX,SY,SZ" (or one value for all three); checked.
Vec3 parse_spacing(const std::string& s);

/// Direction of travel for a camera at azimuth/elevation (degrees) looking at the volume centre:
/// the camera sits at (cos el cos az, cos el sin az, sin el) and rays travel toward the centre.
Vec3 direction_from_angles(double azimuth_deg, double elevation_deg);

}  // namespace drc
