// Built-in analytic scenes: unions of spheres (atoms) and cylinders (bonds) in voxel coordinates,
// deterministic from a seed, and their voxelization. The analytic form is kept so that accuracy
// work can compute exact first hits against the same geometry the volume samples.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "harness/core/view.hpp"
#include "harness/core/volume.hpp"

namespace drc {

struct Sphere {
  Vec3 center;
  double radius;
  double value;
};

struct Cylinder {
  Vec3 a, b;  // axis end points
  double radius;
  double value;
};

struct Scene {
  std::string name;
  std::vector<Sphere> spheres;
  std::vector<Cylinder> cylinders;
};

struct SceneInfo {
  const char* name;
  const char* description;
};
/// The table of built-in scenes (drc list prints it).
const std::vector<SceneInfo>& scene_table();

/// Builds a named scene fitted to dims (voxel centres on integers). Throws std::invalid_argument
/// for an unknown name, listing the known ones.
Scene make_scene(const std::string& name, const Dims& dims, std::uint64_t seed);

/// Samples the scene at voxel centres: a voxel gets the value of the last primitive containing it
/// (bonds first, then atoms), 0 outside. uint8.
Volume voxelize(const Scene& scene, const Dims& dims);

}  // namespace drc
