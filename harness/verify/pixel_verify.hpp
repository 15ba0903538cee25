// The shared verifier of per-pixel kernels (dda, dda_f64, raymarch). Their real rays do not tile
// the voxels, so nothing is demanded bit for bit against a reference; instead, after a trial, the
// verifier checks properties every correct traversal has:
//   - the ScreenImage holds no NaN or Inf anywhere (hit mask 0/1, depth -1 for a miss and
//     finite >= 0 for a hit, unit normals facing the viewer, shade in [0, 1]);
//   - for a kernel with a trace hook, every pixel's ray is replayed through the kernel's own
//     per-ray code: the replay must reproduce the pixel bit for bit (hit, depth, value), stay
//     inside the volume, finish within the kernel's step bound, with t strictly increasing along
//     the ray, and, for 6-connected walks (dda), consecutive voxels one unit apart along the axis
//     the walk says it stepped, in the direction of travel.
// One exception to "strictly increasing", forced by geometry: a ray through a voxel edge (or
// corner) touches the voxels beside the edge in a single point. A 6-connected walk must list one
// of them, entered and left at the same t. So equal t is accepted only inside such a tie: a run
// of steps sharing one t along pairwise distinct axes (at most 3). Ties are counted and reported.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/core/ray_trace.hpp"

namespace drc {

/// Checks one trace; returns an empty string if it is sound, else what is wrong (first step).
/// `ties` (if non-null) is increased by the number of equal-t steps inside edge/corner ties.
std::string check_trace(const RayTrace& trace, const Dims& dims, std::uint64_t* ties = nullptr);

struct PixelReport {
  bool checked = false;  // the checks were made (per-pixel kernel)
  bool traced = false;   // the kernel has a trace hook and every pixel was replayed
  std::uint64_t pixels = 0, rays_crossing = 0, rays_hit = 0;
  std::uint64_t steps_total = 0;  // entries over every replayed ray
  std::uint64_t steps_max = 0;    // longest ray
  std::int64_t step_bound = 0;    // largest bound any ray had
  std::uint64_t ties = 0;         // equal-t steps at exact edge/corner crossings
  std::uint64_t failures = 0;     // pixels that failed a check
  std::string first_bad;          // replayable: kernel, direction, dims, pixel, what
  bool ok() const { return failures == 0; }
};

/// All checks above for a per-pixel kernel's ScreenImage (after finish_screen). Serial; untimed.
PixelReport verify_pixels(const KernelInfo& kernel, const KernelInput& in,
                          const ScreenImage& image);

/// The report as the `visits.pixel_invariants` block of `drc render --verify --json`.
nlohmann::json pixel_report_json(const PixelReport& report);

}  // namespace drc
