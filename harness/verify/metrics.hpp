// Accuracy of a rendered screen against the truth on the same screen
// (harness/verify/ground_truth.hpp). Definitions (also in the README):
// - silhouette_pct: percentage of pixels whose hit/miss differs from the truth;
// - depth_rmse, depth_max_abs, depth_median_abs: over pixels both hit, in voxel units, of
//   continuous depth (the median is robust to pixels where kernel and truth hit different parts);
// - depth_bias: mean signed error (kernel - truth) over pixels both hit;
// - depth_p95_abs: 95th percentile of |depth error| over pixels both hit;
// - rim_pixels (rim_pct of the pixels both hit): pixels both hit whose |depth error| exceeds
//   kRimDepthVoxels, i.e. kernel and truth hit different surfaces (a front sphere's rim over a back
//   one, an occluded part): counted apart so they are seen, not averaged in;
//   depth_rmse_no_rim is the RMSE of the other pixels both hit;
// - normal_mean_deg, normal_p95_deg: angle between rendered and true normals over pixels both hit;
// - psnr_db: of the floating-point shaded image (misses = 0), peak 1: 10 log10(1 / MSE) over all
//   pixels; +inf is reported as 999 when the images are identical.
#pragma once
#include <nlohmann/json.hpp>

#include "harness/core/frame.hpp"

namespace drc {

/// A depth error beyond this is a different surface, not a discretization error: the FR bound
/// (tests/accuracy_test.cpp, one FR step plus the lateral offset within 60 degrees) is 2.96 voxels.
inline constexpr double kRimDepthVoxels = 3.0;

struct AccuracyMetrics {
  double silhouette_pct = 0;
  double depth_rmse = 0, depth_max_abs = 0, depth_median_abs = 0, depth_bias = 0;
  double depth_p95_abs = 0, depth_rmse_no_rim = 0, rim_pct = 0;
  std::uint64_t rim_pixels = 0;
  double normal_mean_deg = 0, normal_p95_deg = 0;
  double psnr_db = 0;
  std::uint64_t both_hit = 0, pixels = 0;
};

AccuracyMetrics compare_to_truth(const ScreenImage& image, const ScreenImage& truth);
nlohmann::json metrics_json(const AccuracyMetrics& m);

/// A difference image for inspection: grey = both miss, shade of |depth error| (0..2 voxels
/// mapped to black..white) where both hit, red = only the kernel hits, blue = only the truth hits.
std::vector<std::uint8_t> difference_rgb(const ScreenImage& image, const ScreenImage& truth);

}  // namespace drc
