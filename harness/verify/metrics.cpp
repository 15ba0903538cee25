#include "harness/verify/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace drc {

AccuracyMetrics compare_to_truth(const ScreenImage& img, const ScreenImage& truth) {
  if (img.width != truth.width || img.height != truth.height) {
    throw std::invalid_argument("compare_to_truth: screens differ in size");
  }
  AccuracyMetrics m;
  const std::size_t n = img.hit.size();
  m.pixels = n;
  std::uint64_t silhouette = 0;
  double depth_sq = 0, shade_sq = 0;
  std::vector<double> angles, abs_err;
  double bias = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ds = (img.hit[i] ? img.shade[i] : 0.0) - (truth.hit[i] ? truth.shade[i] : 0.0);
    shade_sq += ds * ds;
    if (img.hit[i] != truth.hit[i]) {
      ++silhouette;
      continue;
    }
    if (!img.hit[i]) continue;
    ++m.both_hit;
    const double dd = static_cast<double>(img.depth[i]) - static_cast<double>(truth.depth[i]);
    depth_sq += dd * dd;
    bias += dd;
    abs_err.push_back(std::fabs(dd));
    m.depth_max_abs = std::max(m.depth_max_abs, std::fabs(dd));
    double c = 0;
    for (int a = 0; a < 3; ++a)
      c += static_cast<double>(img.normal[3 * i + a]) * truth.normal[3 * i + a];
    angles.push_back(std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.14159265358979323846);
  }
  m.silhouette_pct = n ? 100.0 * static_cast<double>(silhouette) / static_cast<double>(n) : 0.0;
  if (m.both_hit) {
    m.depth_rmse = std::sqrt(depth_sq / static_cast<double>(m.both_hit));
    m.depth_bias = bias / static_cast<double>(m.both_hit);
    std::sort(abs_err.begin(), abs_err.end());
    m.depth_median_abs = abs_err[abs_err.size() / 2];
    m.depth_p95_abs = abs_err[std::min(
        abs_err.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(abs_err.size())))];
    double sq_no_rim = 0;
    for (double e : abs_err) {
      if (e > kRimDepthVoxels) {
        ++m.rim_pixels;
      } else {
        sq_no_rim += e * e;
      }
    }
    const std::uint64_t kept = m.both_hit - m.rim_pixels;
    m.depth_rmse_no_rim = kept ? std::sqrt(sq_no_rim / static_cast<double>(kept)) : 0.0;
    m.rim_pct = 100.0 * static_cast<double>(m.rim_pixels) / static_cast<double>(m.both_hit);
    double sum = 0;
    for (double a : angles) sum += a;
    m.normal_mean_deg = sum / static_cast<double>(angles.size());
    std::sort(angles.begin(), angles.end());
    m.normal_p95_deg = angles[std::min(
        angles.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(angles.size())))];
  }
  const double mse = n ? shade_sq / static_cast<double>(n) : 0.0;
  m.psnr_db = mse > 0 ? 10.0 * std::log10(1.0 / mse) : 999.0;
  return m;
}

nlohmann::json metrics_json(const AccuracyMetrics& m) {
  return {{"silhouette_pct", m.silhouette_pct},
          {"depth_rmse", m.depth_rmse},
          {"depth_max_abs", m.depth_max_abs},
          {"depth_median_abs", m.depth_median_abs},
          {"depth_bias", m.depth_bias},
          {"depth_p95_abs", m.depth_p95_abs},
          {"depth_rmse_no_rim", m.depth_rmse_no_rim},
          {"rim_pixels", m.rim_pixels},
          {"rim_pct", m.rim_pct},
          {"normal_mean_deg", m.normal_mean_deg},
          {"normal_p95_deg", m.normal_p95_deg},
          {"psnr_db", m.psnr_db},
          {"both_hit", m.both_hit},
          {"pixels", m.pixels}};
}

std::vector<std::uint8_t> difference_rgb(const ScreenImage& img, const ScreenImage& truth) {
  std::vector<std::uint8_t> rgb(3 * img.hit.size(), 0);
  for (std::size_t i = 0; i < img.hit.size(); ++i) {
    std::uint8_t r = 40, g = 40, b = 40;
    if (img.hit[i] && truth.hit[i]) {
      const double e =
          std::min(1.0, std::fabs(static_cast<double>(img.depth[i]) - truth.depth[i]) / 2.0);
      r = g = b = static_cast<std::uint8_t>(std::lround(255.0 * e));
    } else if (img.hit[i]) {
      r = 255, g = 40, b = 40;
    } else if (truth.hit[i]) {
      r = 40, g = 90, b = 255;
    }
    rgb[3 * i] = r;
    rgb[3 * i + 1] = g;
    rgb[3 * i + 2] = b;
  }
  return rgb;
}

}  // namespace drc
