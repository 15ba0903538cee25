// Exact first hits of real rays against analytic scenes, in double precision, for the screen the
// kernels render (one ray per pixel centre, travelling along the view's unit direction): the
// truth that accuracy metrics compare every kernel against.
//
// Union of spheres and capped cylinders (the built-in scenes): closed-form ray intersections.
// Marschner–Lobb (Marschner & Lobb, Visualization '94; f_M = 6, alpha = 0.25, iso 0.5): dense
// sampling of the analytic function along each ray plus bisection to 1e-9 voxel.
#pragma once
#include <functional>
#include <limits>

#include "harness/core/frame.hpp"
#include "harness/core/screen.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {

struct TruthHit {
  bool hit = false;
  double t = -1;  // distance from the pixel centre along u == continuous depth
  Vec3 normal{};  // unit, facing the viewer
  double value = 0;
};

/// First hit of the ray o + t u (t >= 0) with the scene's union of the primitives that are object
/// at `threshold`: a primitive is object iff its value is >= threshold, as a voxel is (a voxel
/// takes the value of the last primitive containing it, so where an object primitive overlaps a
/// later primitive below the threshold the voxels say "empty" and this truth says "object"; the
/// built-in scenes keep such overlaps to a few voxels).
TruthHit intersect_scene(const Scene& scene, const Vec3& o, const Vec3& u,
                         double threshold = -std::numeric_limits<double>::infinity());

/// The primitives of `scene` that are object at `threshold` (value >= threshold).
Scene object_primitives(const Scene& scene, double threshold);

/// The truth on the screen at `threshold`: hit, depth (-1 on a miss), normal, value, Lambert shade
/// with the same headlight the renderers use.
ScreenImage ground_truth(const Scene& scene, const View& view, const Screen& screen,
                         double threshold);

/// Voxel coordinates of an N0xN1xN2 sampling (voxel centres on integers) to the cube [-1, 1]^3:
/// p_i -> -1 + 2 p_i / (N_i - 1), the mapping harness/scenes/generators.cpp samples marschner_lobb
/// with.
Vec3 marschner_lobb_coords(const Dims& dims, const Vec3& p);

/// Truth for a continuous field f (voxel coordinates) with iso-value `iso`: samples each ray every
/// `sample_step` voxels inside the volume box [-1/2, n - 1/2]^3 and bisects the first crossing;
/// normal from the central-difference gradient of f (the box face's normal where a ray enters the
/// box already inside the iso-surface).
ScreenImage ground_truth_field(const std::function<double(const Vec3&)>& f, double iso,
                               const View& view, const Screen& screen, double sample_step = 0.02);

/// Lambert shade with the renderers' headlight (0.12 ambient + 0.88 diffuse).
float headlight_shade(const Vec3& normal, const Vec3& u);

}  // namespace drc
