#include "harness/effects.hpp"

#include <fmt/format.h>
#include <stdexcept>

namespace drc {

NormalMode parse_normal_mode(const std::string& s) {
  if (s == "none") return NormalMode::none;
  if (s == "forward") return NormalMode::zbuffer_forward;
  if (s == "central") return NormalMode::zbuffer_central;
  if (s == "gradient") return NormalMode::gradient;
  throw std::invalid_argument(
      fmt::format("unknown normals '{}': expected none, forward, central or gradient", s));
}

Warp parse_warp(const std::string& s) {
  if (s == "nearest") return Warp::nearest;
  if (s == "bilinear") return Warp::bilinear;
  throw std::invalid_argument(fmt::format("unknown warp '{}': expected nearest or bilinear", s));
}

Shading parse_shading(const std::string& s) {
  if (s == "none") return Shading::none;
  if (s == "lambert") return Shading::lambert;
  throw std::invalid_argument(fmt::format("unknown shading '{}': expected none or lambert", s));
}

const char* normal_mode_name(NormalMode m) {
  switch (m) {
    case NormalMode::none: return "none";
    case NormalMode::zbuffer_forward: return "forward";
    case NormalMode::zbuffer_central: return "central";
    case NormalMode::gradient: return "gradient";
  }
  return "?";
}
const char* warp_name(Warp w) { return w == Warp::nearest ? "nearest" : "bilinear"; }
const char* shading_name(Shading s) { return s == Shading::none ? "none" : "lambert"; }

void check_effects(const ImageEffects& e) {
  if (e.shading == Shading::lambert && e.normals == NormalMode::none) {
    throw std::invalid_argument("Lambert shading needs normals: pick --normals or --shading none");
  }
}

}  // namespace drc
