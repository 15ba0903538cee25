// Verification of the projections other than first_hit (mip, xray, composite) for ray-space
// kernels: the same FR rays computed in another traversal order must give the same ray image bit
// for bit, and the visit histogram must match what the projection reads.
#pragma once
#include <string>

#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"

namespace drc {

/// Checks `image` (the kernel's ray image of in.params.projection, rendered with `visits`
/// counting) against the reference kernel's: full_scan's (fr_ray's when the kernel is full_scan),
/// an independent scan order of the same rays. Also: mip and xray test every voxel exactly once
/// (their rays tile the volume, fr-lines.md §3); composite tests none twice (early termination
/// leaves the rest untested); xray of integer voxels without attenuation conserves mass (image sum
/// == volume sum, exactly, in int64). Fills report.histogram; returns the first failure, or "".
std::string verify_projection(const KernelInfo& kernel, const KernelInput& in,
                              const ParallelOptions& parallel, const RayImage& image,
                              const VisitCounts& visits, VisitReport& report);

/// One line naming what verify_projection checked for these parameters (for records).
std::string projection_checks(const RenderParams& params);

}  // namespace drc
