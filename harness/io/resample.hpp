// Resampling a volume to other dims, so one dataset serves a size sweep.
//
// Voxels are cell-centred: output voxel i of n_out along an axis sits at input coordinate
// u = (i + 0.5) * n_in / n_out - 0.5, so the volume's extent [-0.5, n - 0.5] maps onto itself.
//   nearest    the input voxel nearest u (ties go up): values are copied, never invented.
//   trilinear  the tensor-product linear interpolation at u, clamped at the faces.
//   box        the mean of the input over the output cell, weighted by overlap (an area
//              average; equal to nearest when upsampling). The filter for downsampling.
// The output keeps the input's voxel type (integers round to nearest, clamped).
#pragma once
#include <optional>
#include <string>

#include "harness/core/volume.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {

enum class ResampleFilter { nearest, trilinear, box };

const char* filter_name(ResampleFilter f);
/// "nearest", "trilinear" or "box"; throws std::invalid_argument naming them otherwise.
ResampleFilter parse_filter(const std::string& s);

/// Throws std::invalid_argument when out_dims are not positive or the result exceeds max_bytes
/// (checked before allocating).
Volume resample(const Volume& in, const Dims& out_dims, ResampleFilter filter,
                std::uint64_t max_bytes = Volume::kDefaultMaxBytes);

/// The scene in the resampled volume's voxel coordinates, when the scale is the same on all three
/// axes (spheres stay spheres); nullopt otherwise.
std::optional<Scene> resample_scene(const Scene& scene, const Dims& in_dims, const Dims& out_dims);

}  // namespace drc
