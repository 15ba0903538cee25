// The image stages after a cast (fr-lines.md §5, the paper's "geometric correction"): normals, the
// warp of the ray image onto the screen, and shading. Each runs in parallel over rows on oneTBB,
// steps the geometry (harness/render/ray_geometry.hpp) instead of setting it up per pixel, and
// fuses with the stage it feeds where nothing else reads between them (Lambert shading runs inside
// the warp of a first-hit ray image and inside the pixel normals). The nearest first-hit warp
// maps and gathers only the pixels near the rectangle of rays that hold the hits; the others are
// written as misses. Its buffers live in StageBuffers, kept across frames: a steady frame
// allocates nothing. The images are the
// reference definitions' bit for bit (nearest warp, every normal mode and shading); the bilinear
// warp weighs the stepped ray coordinates, within 2^-30 of the reference's (tests/
// image_stages_test.cpp). No stage depends on the tiling: any thread count gives the same bits.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/render/effects.hpp"

namespace drc {

/// What the image stages keep across frames (per-view tables, per-ray normals, per-thread rows).
/// Copying gives empty buffers (a copy never shares scratch with its source).
class StageBuffers {
 public:
  StageBuffers();
  ~StageBuffers();
  StageBuffers(const StageBuffers&);
  StageBuffers& operator=(const StageBuffers&);
  StageBuffers(StageBuffers&&) noexcept;
  StageBuffers& operator=(StageBuffers&&) noexcept;

  struct Impl;
  Impl& impl();
  /// Pixels of the last nearest warp (of those it mapped: the pixels near its hits) whose stepped
  /// ray coordinate lay within the map's margin of a rounding boundary, so nearest_ray rounded
  /// them itself.
  std::uint64_t nearest_fallbacks() const;

 private:
  std::unique_ptr<Impl> impl_;
};

/// The image stages of one frame: for ray-space kernels per-ray normals by differences of the
/// discrete z-buffer (as 3D hit positions), then the warp onto the screen (nearest or bilinear,
/// which writes every pixel); for pixel-space kernels normals from differences of the screen depth
/// unless the kernel computed its own; then shading. `effects` picks each stage; `times` receives
/// each stage that ran (the record's "which stages ran") and the seconds of each pass.
void run_image_stages(const KernelInfo& kernel, const KernelInput& in, const RayImage& rays,
                      ScreenImage& screen, StageBuffers& buffers, const ImageEffects& effects,
                      StageTimes& times);

/// The projection's value per ray for --ray-image: first_hit the discrete depth (-1: no hit), mip
/// the maximum, xray the sum, composite the accumulated opacity (0 for rays missing the volume).
std::vector<float> ray_projection_values(const RayImage& rays, Projection p);

}  // namespace drc
