#include "harness/io/transfer_files.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace drc {

namespace {

struct Stop {
  double t, r, g, b;
};

// Colour stops on t in [0, 1]; viridis and magma sampled from matplotlib's tables at 9 points,
// coolwarm is Moreland's diverging map (ParaView's default), bone and skin are CT-style ramps.
const std::vector<Stop>& stops(const std::string& name) {
  static const std::vector<std::pair<std::string, std::vector<Stop>>> kMaps = {
      {"grey", {{0, 0, 0, 0}, {1, 1, 1, 1}}},
      {"bone",
       {{0, 0, 0, 0}, {0.375, 0.329, 0.329, 0.455}, {0.75, 0.651, 0.78, 0.78}, {1, 1, 1, 1}}},
      {"skin",
       {{0, 0.2, 0.05, 0.02}, {0.3, 0.75, 0.45, 0.35}, {0.6, 0.95, 0.8, 0.7}, {1, 1, 0.98, 0.95}}},
      {"viridis",
       {{0, 0.267, 0.005, 0.329},
        {0.125, 0.283, 0.141, 0.458},
        {0.25, 0.254, 0.265, 0.530},
        {0.375, 0.207, 0.372, 0.553},
        {0.5, 0.164, 0.471, 0.558},
        {0.625, 0.128, 0.567, 0.551},
        {0.75, 0.135, 0.659, 0.518},
        {0.875, 0.478, 0.821, 0.318},
        {1, 0.993, 0.906, 0.144}}},
      {"magma",
       {{0, 0.001, 0.000, 0.014},
        {0.125, 0.113, 0.065, 0.277},
        {0.25, 0.317, 0.071, 0.485},
        {0.375, 0.512, 0.128, 0.506},
        {0.5, 0.716, 0.215, 0.475},
        {0.625, 0.904, 0.313, 0.390},
        {0.75, 0.987, 0.536, 0.382},
        {0.875, 0.997, 0.772, 0.528},
        {1, 0.987, 0.991, 0.750}}},
      {"coolwarm",
       {{0, 0.230, 0.299, 0.754}, {0.5, 0.865, 0.865, 0.865}, {1, 0.706, 0.016, 0.150}}},
  };
  for (const auto& [n, s] : kMaps) {
    if (n == name) return s;
  }
  throw std::invalid_argument(fmt::format("unknown transfer function preset '{}': known are {}",
                                          name, fmt::join(transfer_preset_names(), ", ")));
}

double opacity_ramp(double t) {
  // Transparent at the low end (air, background), half opaque at the top.
  return t < 0.1 ? 0.0 : 0.6 * (t - 0.1) / 0.9;
}

}  // namespace

const std::vector<std::string>& transfer_preset_names() {
  static const std::vector<std::string> names = {"grey",    "bone",  "skin",
                                                 "viridis", "magma", "coolwarm"};
  return names;
}

bool is_transfer_preset(const std::string& name) {
  const auto& n = transfer_preset_names();
  return std::find(n.begin(), n.end(), name) != n.end();
}

TransferFunction transfer_preset(const std::string& name, double lo, double hi) {
  if (!(hi > lo)) hi = lo + 1;
  TransferFunction tf;
  for (const Stop& s : stops(name)) {
    tf.points.push_back({lo + s.t * (hi - lo), s.r, s.g, s.b, opacity_ramp(s.t)});
  }
  // The ramp's knee at t = 0.1 as its own point, so the map is transparent below it.
  tf.points.push_back({lo + 0.1 * (hi - lo), 0, 0, 0, 0});
  std::stable_sort(
      tf.points.begin(), tf.points.end(),
      [](const TransferPoint& a, const TransferPoint& b) { return a.value < b.value; });
  // The knee's colour: interpolated from its neighbours.
  for (std::size_t i = 1; i + 1 < tf.points.size(); ++i) {
    TransferPoint& p = tf.points[i];
    if (p.alpha != 0 || p.r != 0 || p.g != 0 || p.b != 0 || p.value == lo) continue;
    const TransferPoint &a = tf.points[i - 1], &b = tf.points[i + 1];
    const double w = b.value > a.value ? (p.value - a.value) / (b.value - a.value) : 0;
    p.r = a.r + w * (b.r - a.r);
    p.g = a.g + w * (b.g - a.g);
    p.b = a.b + w * (b.b - a.b);
  }
  tf.check();
  return tf;
}

TransferFunction read_paraview_colormap(const std::string& path, double lo, double hi) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("cannot open colour map '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string what = fmt::format("colour map '{}'", path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(fmt::format("{}: not JSON ({})", what, e.what()));
  }
  if (j.is_array()) {
    if (j.empty()) throw std::invalid_argument(fmt::format("{}: an empty array", what));
    j = j[0];
  }
  if (!j.is_object() || !j.contains("RGBPoints") || !j["RGBPoints"].is_array()) {
    throw std::invalid_argument(fmt::format(
        "{}: expected a ParaView colour map with \"RGBPoints\": [x, r, g, b, ...]", what));
  }
  auto numbers = [&](const nlohmann::json& a, std::size_t group, const char* key) {
    std::vector<double> v;
    for (const auto& x : a) {
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        throw std::invalid_argument(fmt::format("{}: {} holds a non-number", what, key));
      v.push_back(x.get<double>());
    }
    if (v.empty() || v.size() % group != 0 || v.size() > 4 * 4096) {
      throw std::invalid_argument(
          fmt::format("{}: {} must hold groups of {} numbers", what, key, group));
    }
    return v;
  };
  const std::vector<double> rgb = numbers(j["RGBPoints"], 4, "RGBPoints");
  std::vector<double> opacity;
  if (j.contains("Points")) opacity = numbers(j["Points"], 4, "Points");
  for (std::size_t i = 4; i < rgb.size(); i += 4) {
    if (!(rgb[i] >= rgb[i - 4])) {
      throw std::invalid_argument(fmt::format(
          "{}: RGBPoints x values must be non-decreasing ({} after {})", what, rgb[i], rgb[i - 4]));
    }
  }
  const double x0 = rgb.front(), x1 = rgb[rgb.size() - 4];
  if (!(hi > lo)) hi = lo + 1;
  auto to_value = [&](double x) { return x1 > x0 ? lo + (x - x0) / (x1 - x0) * (hi - lo) : lo; };
  auto alpha_at = [&](double x) {
    if (opacity.empty()) return 0.6 * (x1 > x0 ? (x - x0) / (x1 - x0) : 1.0);
    // Piecewise linear through the (x, opacity) pairs (midpoint and sharpness ignored).
    if (x <= opacity[0]) return opacity[1];
    for (std::size_t i = 4; i < opacity.size(); i += 4) {
      if (x <= opacity[i]) {
        const double w =
            opacity[i] > opacity[i - 4] ? (x - opacity[i - 4]) / (opacity[i] - opacity[i - 4]) : 1;
        return opacity[i - 3] + w * (opacity[i + 1] - opacity[i - 3]);
      }
    }
    return opacity[opacity.size() - 3];
  };
  TransferFunction tf;
  for (std::size_t i = 0; i < rgb.size(); i += 4) {
    tf.points.push_back({to_value(rgb[i]), rgb[i + 1], rgb[i + 2], rgb[i + 3],
                         std::clamp(alpha_at(rgb[i]), 0.0, 1.0)});
  }
  try {
    tf.check();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", what, e.what()));
  }
  return tf;
}

}  // namespace drc
