// What a frame is made of: the ray image (one entry per FR ray (k1, k2), the paper's
// "intermediate screen"), the screen image (one entry per pixel of the final screen), and the
// counters of fr-lines.md §6.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "harness/core/view.hpp"

namespace drc {

struct Counters {
  std::uint64_t rays_rectangle = 0;  // (k1, k2) pairs, or screen pixels for per-pixel kernels
  std::uint64_t rays_crossing = 0;   // rays whose span inside the volume is non-empty
  std::uint64_t rays_hit = 0;        // rays that found a voxel >= threshold
  // One meaning per counter (issue 16). A voxel is *decided* (object or not) either by a test of
  // its value or by a proof that it is empty without a test (empty-space skipping: outside the
  // occupied box, in a brick whose maximum is below the threshold); decided = tested + proven
  // empty, which is what the kernel tests without skipping. A test of several voxels at once (a
  // vector compare of a block) tests each of them.
  std::uint64_t voxels_tested = 0;        // voxel value tests against the threshold
  std::uint64_t voxels_proven_empty = 0;  // voxels decided empty without a test of their value
  // Kernels that sample a reconstructed field (raymarch) decide no voxel: they evaluate samples,
  // each interpolated from several voxel reads.
  std::uint64_t samples = 0;      // field evaluations (march and refinement samples)
  std::uint64_t voxel_reads = 0;  // voxel loads those samples made (8 per trilinear sample)
  std::uint64_t voxels_decided() const { return voxels_tested + voxels_proven_empty; }
  Counters& operator+=(const Counters& o) {
    rays_rectangle += o.rays_rectangle;
    rays_crossing += o.rays_crossing;
    rays_hit += o.rays_hit;
    voxels_tested += o.voxels_tested;
    voxels_proven_empty += o.voxels_proven_empty;
    samples += o.samples;
    voxel_reads += o.voxel_reads;
    return *this;
  }
  bool operator==(const Counters&) const = default;
};

/// Largest ray image or screen image, in entries (2^28: 3 GiB of ray image, 7 GB of screen).
/// Thin volumes make huge ray rectangles (65536x1x1 under (1,1,1) has 2^32 rays, of which 65536
/// cross it): reset() refuses those with std::invalid_argument instead of exhausting memory.
inline constexpr std::int64_t kMaxImageEntries = std::int64_t{1} << 28;

/// Per-ray first hits. Row r is k1 = k1_min + r, column c is k2 = k2_min + c.
struct RayImage {
  std::int64_t k1_min = 0, k2_min = 0;
  std::int64_t rows = 0, cols = 0;
  std::vector<std::int32_t> depth;  // discrete depth (§3) of the hit voxel, -1: no hit
  std::vector<std::int32_t> hit_x;  // normalized major coordinate of the hit voxel, -1: no hit
  std::vector<float> value;         // value of the hit voxel, 0: no hit
  // Projections other than first_hit (harness/core/kernel.hpp Projection); empty unless requested,
  // so first-hit images compare as before. mip: depth/hit_x/value hold the first voxel of maximal
  // value (every crossing ray "hits").
  std::vector<std::int64_t> sum;  // xray, integer voxels, no attenuation: the exact sum, 0: miss
  std::vector<double> accum;      // xray otherwise: the (attenuated) sum, 0: miss
  std::vector<double> rgba;       // composite: 4 per ray, premultiplied colour and opacity A

  void reset(const View& view);
  /// Sizes the buffers a projection writes (0..3 = first_hit, mip, xray, composite);
  /// `exact_sum`: xray into `sum` rather than `accum`.
  void reset(const View& view, int projection, bool exact_sum);
  std::size_t at(std::int64_t k1, std::int64_t k2) const {
    return static_cast<std::size_t>((k1 - k1_min) * cols + (k2 - k2_min));
  }
  bool hit(std::size_t i) const { return depth[i] >= 0; }
  bool operator==(const RayImage&) const = default;
};

/// Per-pixel results on the final screen; every kernel fills the same buffers so images compare
/// pixel by pixel. Row 0 is the top.
struct ScreenImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> hit;  // 1 where the pixel's ray found the surface
  std::vector<float> depth;       // continuous depth (View::continuous_depth), -1 for a miss
  std::vector<float> normal;      // 3 per pixel, unit, facing the viewer; 0 for a miss
  std::vector<float> value;       // value of the hit voxel or sample
  std::vector<float> shade;       // shaded intensity in [0, 1]
  std::vector<float> rgb;         // composite only: 3 per pixel in [0, 1]; empty otherwise

  void reset(int w, int h);
  std::size_t at(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
};

}  // namespace drc
