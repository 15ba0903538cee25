// View set-up of the Figueiredo–Reveillès parallel rays (fr-lines.md §1–3).
//
// A View fixes, for a volume of dims n and an integer direction of travel d, the normalized
// frame (major axis M, the two others Y and Z, signs), the line parameters w, a1, a2, c, the
// rectangle of ray indices (k1, k2), and answers in O(1) 64-bit integer arithmetic: the span of a
// ray inside the volume, the ray and the depth of any voxel.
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
  View(const Dims& dims, const IVec3& direction);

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

  /// Unit direction of travel, original frame.
  Vec3 unit_direction() const { return unit_; }
  /// Continuous depth of an original-frame point: distance along the unit direction from the
  /// near plane of the volume's bounding sphere (centre at the volume centre, radius
  /// bounding_radius()), so every point of the volume has depth >= 0. Every kernel reports depth
  /// in this one convention; -1 marks a miss.
  double continuous_depth(const Vec3& p) const;
  Vec3 volume_center() const;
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

/// Direction of travel for a camera at azimuth/elevation (degrees) looking at the volume centre:
/// the camera sits at (cos el cos az, cos el sin az, sin el) and rays travel toward the centre.
Vec3 direction_from_angles(double azimuth_deg, double elevation_deg);

}  // namespace drc
