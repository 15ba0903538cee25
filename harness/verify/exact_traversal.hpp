// The exact reference for the floating-point DDA and the hard-case suite: which voxels a real ray
// crosses, computed in exact rational arithmetic (GMP), with no rounding anywhere.
//
// Voxel p is the closed unit cube [p - 1/2, p + 1/2]^3 (dda.cpp's convention); the volume box is
// [-1/2, n_i - 1/2]. The ray is {o + t u : t >= 0} (as the DDA clips it, t >= 0), o and u rational.
// Every voxel the ray meets falls in exactly one class:
//   interior  the ray crosses the open cube (a positive length inside it);
//   boundary  a positive length in common, but only on the cube's boundary: the ray lies in one of
//             its faces or along one of its edges (a zero component whose coordinate is k + 1/2);
//   touched   exactly one point in common: the ray crosses an edge or a corner of the cube, or
//             starts or ends on it.
// The reference set of the issue, "the voxels the real line crosses with positive length", is
// interior + boundary. A 6-connected walk cannot avoid the touched voxels at an exact edge or
// corner crossing (it must pass through one of the voxels beside the edge, entered and left at the
// same t), and along a face it visits one of the two sides: compare_traversal() separates those
// forced differences from real errors (a skipped interior voxel, a voxel the ray does not touch).
//
// Method: all six inputs are scaled by one common integer L (the lcm of their denominators, times
// 2 so voxel boundaries k + 1/2 become integers (2k + 1) L / 2), then the ray is walked from plane
// crossing to plane crossing as a DDA would be, except that every parameter t is an exact fraction
// (numerator, positive denominator) of GMP integers, compared by cross-multiplication. Between two
// consecutive crossings the ray lies in one cell of the plane arrangement (1, 2 or 4 voxels: more
// than one only when it runs in a face or along an edge); at a crossing the voxels holding the
// crossing point but no positive length are the touched ones. Cost: O(n0 + n1 + n2) big-integer
// products per ray. Every finite float and double is a dyadic rational, so the kernels' own
// inputs convert without loss (rational_ray).
#pragma once
#include <gmpxx.h>

#include <array>
#include <cstdint>
#include <vector>

#include "harness/core/view.hpp"

namespace drc {

using Rational = mpq_class;

/// A ray with rational origin and direction (direction != 0; any length).
struct RationalRay {
  std::array<Rational, 3> origin, direction;
};

/// The exact rationals of finite doubles (floats convert to double exactly). Throws
/// std::invalid_argument for a non-finite component or a zero direction.
RationalRay rational_ray(const Vec3& origin, const Vec3& direction);

struct ExactTraversal {
  bool crossed = false;         // the ray meets the closed box in a segment of positive length
  std::vector<IVec3> interior;  // in order of travel
  std::vector<IVec3> boundary;  // in order of travel (two sides of a face at once: sorted)
  std::vector<IVec3> touched;   // sorted
  std::size_t positive_length() const { return interior.size() + boundary.size(); }
};

/// The voxels of `dims` that `ray` meets, classified as above.
ExactTraversal exact_traversal(const Dims& dims, const RationalRay& ray);

/// A traversal's visited voxels against the exact reference R = interior + boundary.
struct TraversalMismatch {
  std::uint64_t rays = 0;             // rays compared
  std::uint64_t rays_differing = 0;   // rays whose visited set is not R
  std::uint64_t rays_wrong = 0;       // rays with a difference not forced by geometry (errors())
  std::uint64_t reference = 0;        // |R|, summed
  std::uint64_t visited = 0;          // |D|, distinct visited voxels, summed
  std::uint64_t missed = 0;           // |R \ D|
  std::uint64_t extra = 0;            // |D \ R|
  std::uint64_t missed_interior = 0;  // |interior \ D|: the walk skipped a voxel the ray crosses
  std::uint64_t extra_untouched = 0;  // |D \ (R + touched)|: visited a voxel the ray never meets
  std::uint64_t repeats = 0;          // visits of a voxel already visited by the same ray

  TraversalMismatch& operator+=(const TraversalMismatch& o);
  /// True when a difference is not forced by geometry: a skipped interior voxel, a voxel the ray
  /// never meets, or a repeat. (Touched voxels at edge/corner ties and the unvisited side of a face
  /// are forced on any 6-connected walk.)
  bool errors() const { return missed_interior != 0 || extra_untouched != 0 || repeats != 0; }
};

/// Compares one ray's visited voxels (in any order) with its exact traversal.
TraversalMismatch compare_traversal(const ExactTraversal& exact, const std::vector<IVec3>& visited);

}  // namespace drc
