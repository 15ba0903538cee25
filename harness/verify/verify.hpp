// The shared verifier (fr-lines.md §3, §6). It recomputes, independently of any kernel, what the
// FR rays must produce, by scanning every voxel once and assigning it to its ray arithmetically,
// and checks a kernel's ray image and per-voxel visit counts against it.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"

namespace drc {

/// The reference first-hit ray image: per ray the minimal naive depth among its voxels >=
/// threshold, by a full scan (fr-lines.md §3). Independent of every kernel's traversal.
RayImage reference_ray_image(const Volume& volume, const View& view, double threshold);

struct VisitReport {
  std::array<std::uint64_t, 4> histogram{};          // voxels tested 0, 1, 2, 3+ times
  std::array<std::uint64_t, 4> decided_histogram{};  // voxels tested or proven empty 0..3+ times
  std::uint64_t skipped = 0;                         // voxels counted as proven empty (skipping)
  std::uint64_t skipped_twice = 0;  // voxels skipped more than once, or both skipped and tested
  bool checked_fr = false;          // the FR checks below were made
  bool image_exact = false;         // ray image == reference_ray_image
  bool visit_all = false;           // held to the visit-all contract (exactly_once), else first hit
  // The set the verdicts cover: the voxels *decided* (tested or proven empty), which is the voxels
  // tested when nothing was proven empty (covered_set()). Each voxel of it is tested or proven
  // empty, never both, never twice; and each ray's hit voxel is tested.
  bool exactly_once = false;     // visit-all: every voxel of the volume decided exactly once
  bool front_set_exact = false;  // first hit: decided set == voxels in front of + each hit
  std::string first_bad;         // replayable description of the first failure, empty if none
  bool ok() const;
  /// "tested" when no voxel was proven empty, else "decided".
  const char* covered_set() const { return skipped > 0 ? "decided" : "tested"; }
};

/// Histogram only (per-pixel kernels: their holes and repeats are measured, not asserted).
VisitReport visit_histogram(const VisitCounts& visits);

/// Kernel-equality check of two ray images (kernels that share the FR rays: fr_ray, full_scan,
/// ...): empty if they have the same rectangle and the same depth, hit_x and value bit for bit,
/// else the first differing ray (k1, k2) with both entries, prefixed by `where`.
std::string compare_ray_images(const RayImage& expected, const RayImage& actual,
                               const std::string& where = {});

/// Full FR check of a ray-space kernel's output.
/// A kernel registered with honours_early_termination = false (full_scan) is held to visit-all.
VisitReport verify_fr(const Volume& volume, const View& view, const RenderParams& params,
                      const RayImage& image, const VisitCounts& visits,
                      const std::string& kernel_name);

}  // namespace drc
