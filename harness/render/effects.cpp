#include "harness/render/effects.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "harness/core/kernel.hpp"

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

FrDepth parse_fr_depth(const std::string& s) {
  if (s == "centre") return FrDepth::centre;
  if (s == "entry") return FrDepth::entry;
  throw std::invalid_argument(fmt::format("unknown fr_depth '{}': expected centre or entry", s));
}

const char* fr_depth_name(FrDepth d) {
  return d == FrDepth::centre ? "centre" : "entry";
}

Shading parse_shading(const std::string& s) {
  if (s == "none") return Shading::none;
  if (s == "lambert") return Shading::lambert;
  if (s == "grey") return Shading::grey;
  if (s == "phong") return Shading::phong;
  throw std::invalid_argument(
      fmt::format("unknown shading '{}': expected none, lambert, grey or phong", s));
}

const char* normal_mode_name(NormalMode m) {
  switch (m) {
    case NormalMode::none:
      return "none";
    case NormalMode::zbuffer_forward:
      return "forward";
    case NormalMode::zbuffer_central:
      return "central";
    case NormalMode::gradient:
      return "gradient";
  }
  return "?";
}
const char* warp_name(Warp w) {
  return w == Warp::nearest ? "nearest" : "bilinear";
}
const char* shading_name(Shading s) {
  switch (s) {
    case Shading::none:
      return "none";
    case Shading::lambert:
      return "lambert";
    case Shading::grey:
      return "grey";
    case Shading::phong:
      return "phong";
  }
  return "?";
}

void check_effects(const ImageEffects& e) {
  if ((e.shading == Shading::lambert || e.shading == Shading::phong) &&
      e.normals == NormalMode::none) {
    throw std::invalid_argument(
        fmt::format("{} shading needs normals: pick --normals or --shading none",
                    e.shading == Shading::lambert ? "Lambert" : "Blinn-Phong"));
  }
}

void check_effects(const ImageEffects& e, Projection p) {
  check_effects(e);
  if (p != Projection::first_hit && e.normals != NormalMode::none) {
    throw std::invalid_argument(fmt::format(
        "normals need a surface: projection {} has none (use normals=none)", projection_name(p)));
  }
}

ImageEffects default_effects(Projection p) {
  ImageEffects e;
  if (p != Projection::first_hit) {
    e.normals = NormalMode::none;
    e.shading = p == Projection::composite ? Shading::none : Shading::grey;
  }
  return e;
}

}  // namespace drc

// --- Projections and transfer functions (declared in harness/core/kernel.hpp) ---

namespace drc {

Projection parse_projection(const std::string& s) {
  if (s == "first_hit") return Projection::first_hit;
  if (s == "mip") return Projection::mip;
  if (s == "xray") return Projection::xray;
  if (s == "composite") return Projection::composite;
  throw std::invalid_argument(
      fmt::format("unknown projection '{}': expected first_hit, mip, xray or composite", s));
}

const char* projection_name(Projection p) {
  switch (p) {
    case Projection::first_hit:
      return "first_hit";
    case Projection::mip:
      return "mip";
    case Projection::xray:
      return "xray";
    case Projection::composite:
      return "composite";
  }
  return "?";
}

std::array<double, 4> TransferFunction::operator()(double v) const {
  const auto rgba = [](const TransferPoint& p) {
    return std::array<double, 4>{p.r, p.g, p.b, p.alpha};
  };
  if (points.empty()) return {0, 0, 0, 0};
  if (v <= points.front().value) return rgba(points.front());
  for (std::size_t i = 1; i < points.size(); ++i) {
    const TransferPoint& hi = points[i];
    if (v <= hi.value) {
      const TransferPoint& lo = points[i - 1];
      const double span = hi.value - lo.value;
      const double t = span > 0 ? (v - lo.value) / span : 1.0;
      return {lo.r + t * (hi.r - lo.r), lo.g + t * (hi.g - lo.g), lo.b + t * (hi.b - lo.b),
              lo.alpha + t * (hi.alpha - lo.alpha)};
    }
  }
  return rgba(points.back());
}

void TransferFunction::check() const {
  if (points.empty()) throw std::invalid_argument("transfer function: no control points");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const TransferPoint& p = points[i];
    for (double c : {p.r, p.g, p.b, p.alpha}) {
      if (!(c >= 0.0 && c <= 1.0)) {
        throw std::invalid_argument(
            fmt::format("transfer function point {}: colour and alpha must lie in [0, 1]", i));
      }
    }
    if (i > 0 && !(points[i - 1].value <= p.value)) {
      throw std::invalid_argument(
          fmt::format("transfer function point {}: values must be non-decreasing", i));
    }
  }
}

TransferFunction default_transfer_function(double vmax) {
  const double m = vmax > 0 ? vmax : 1.0;
  return {{{0.0, 0.0, 0.0, 0.0, 0.0},
           {0.1 * m, 0.2, 0.3, 0.9, 0.0},
           {0.4 * m, 0.9, 0.6, 0.3, 0.05},
           {m, 1.0, 0.95, 0.85, 0.5}}};
}

nlohmann::json effects_json(const RenderParams& params, const ImageEffects& e,
                            const StageTimes& ran) {
  nlohmann::json j;
  j["projection"] = projection_name(params.projection);
  if (params.projection == Projection::xray) j["attenuation"] = params.attenuation;
  if (params.projection == Projection::composite) {
    j["opacity_threshold"] = params.opacity_threshold;
    nlohmann::json points = nlohmann::json::array();
    for (const TransferPoint& p : params.transfer.points)
      points.push_back({p.value, p.r, p.g, p.b, p.alpha});
    j["transfer_function"] = points;
  }
  if (ran.normals_ran) j["normals"] = normal_mode_name(e.normals);
  if (ran.warp_ran) j["warp"] = warp_name(e.warp);
  if (ran.warp_ran && params.projection == Projection::first_hit)
    j["fr_depth"] = fr_depth_name(e.fr_depth);
  if (ran.shade_ran) j["shading"] = shading_name(e.shading);
  return j;
}

nlohmann::json stages_json(const StageTimes& t) {
  nlohmann::json j = nlohmann::json::object();
  // Shading fused into a pass is timed with it: into the warp where a warp ran, else the normals.
  const bool into_warp = t.shade_fused && t.warp_ran;
  const bool into_normals = t.shade_fused && !t.warp_ran && t.normals_ran;
  if (t.normals_ran) j[into_normals ? "normals+shade" : "normals"] = t.normals_s;
  if (t.warp_ran) j[into_warp ? "warp+shade" : "warp"] = t.warp_s;
  if (t.shade_ran && !t.shade_fused) j["shade"] = t.shade_s;
  return j;
}

// The one table of scene defaults: volumes from generators that are densities (CT-like phantom,
// cloud) want a projection, not a surface. Every other scene (the built-in molecules, files)
// renders its first hit with normals and Lambert.
Projection scene_default_projection(const std::string& scene) {
  static const std::pair<const char*, Projection> table[] = {
      {"cloud", Projection::mip},
      {"shepp_logan", Projection::xray},
      {"ramp", Projection::xray},
      {"marschner_lobb", Projection::mip},
  };
  for (const auto& [name, projection] : table) {
    if (scene == name) return projection;
  }
  return Projection::first_hit;
}

TransferFunction parse_transfer_function(const std::string& s) {
  TransferFunction tf;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = std::min(s.find(';', start), s.size());
    const std::string item = s.substr(start, end - start);
    TransferPoint p{};
    int consumed = 0;
    if (std::sscanf(item.c_str(), "%lf:%lf:%lf:%lf:%lf%n", &p.value, &p.r, &p.g, &p.b, &p.alpha,
                    &consumed) != 5 ||
        consumed != static_cast<int>(item.size())) {
      throw std::invalid_argument(fmt::format(
          "bad transfer function point '{}': expected value:r:g:b:alpha (';' between points)",
          item));
    }
    tf.points.push_back(p);
    start = end + 1;
  }
  tf.check();
  return tf;
}

}  // namespace drc
