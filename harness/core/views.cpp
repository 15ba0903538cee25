#include "harness/core/views.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace drc {

std::vector<NamedView> paper12_views(std::int64_t precision) {
  // Twelve points of a Fibonacci spiral on the sphere: evenly spread and in general position.
  // (The icosahedron's vertices would be the 5-fold axes of C60: twelve identical pictures.)
  constexpr double kGoldenAngle = 2.39996322972865332;
  std::vector<NamedView> views;
  for (int i = 0; i < 12; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / 12.0;
    const double r = std::sqrt(1.0 - z * z);
    const double theta = kGoldenAngle * i;
    const Vec3 eye{r * std::cos(theta), r * std::sin(theta), z};
    views.push_back(
        {fmt::format("v{:02d}", i), quantize_direction({-eye[0], -eye[1], -eye[2]}, precision)});
  }
  return views;
}

std::vector<NamedView> preset_views(const std::string& name, std::int64_t precision) {
  if (name == "paper12") return paper12_views(precision);
  if (name == "axes6") {
    return {{"+x", {1, 0, 0}},  {"-x", {-1, 0, 0}}, {"+y", {0, 1, 0}},
            {"-y", {0, -1, 0}}, {"+z", {0, 0, 1}},  {"-z", {0, 0, -1}}};
  }
  throw std::invalid_argument(
      fmt::format("unknown view preset '{}': known presets are paper12, axes6", name));
}

}  // namespace drc
