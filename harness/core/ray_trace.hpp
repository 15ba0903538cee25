// What a per-pixel kernel's trace hook reports of one real ray (KernelInfo::trace): the voxels it
// walked and their t, replayed by the pixel verifier. Kernels fill it; the verifier reads it.
#pragma once
#include <cstdint>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/volume.hpp"

namespace drc {

/// One real ray's traversal as the kernel walked it (filled by KernelInfo::trace).
struct RayTrace {
  Vec3 origin{}, direction{};  // as the kernel used them (rounded to its scalar type)
  bool crossed = false;        // the ray's segment inside the volume box is non-empty
  double t_enter = 0, t_exit = 0;
  std::vector<IVec3> voxels;    // dda: visited voxels in order; raymarch: voxel containing
                                // each march sample
  std::vector<double> t;        // dda: entry t of each voxel; raymarch: t of each march sample
  std::vector<int> step_axis;   // dda: axis stepped to reach voxels[i], -1 for the first
  std::int64_t step_bound = 0;  // the kernel's hard bound on entries per ray
  bool bound_reached = false;   // the walk stopped at the bound, not at t_exit or a hit
  bool left_box = false;        // a step left the index range (the guard fired)
  bool six_connected = false;   // the kernel claims 6-connected steps (dda)
  bool hit = false;
  double depth = -1;  // as the kernel computed it, before rounding to float
  float value = 0;
};

}  // namespace drc
