#include "harness/io/camera_file.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "harness/io/json_reader.hpp"

namespace drc {

namespace {

Vec3 get_vec3(const nlohmann::json& v, const std::string& path) {
  if (!v.is_array() || v.size() != 3) throw ConfigError(path, "expected an array of 3 numbers");
  return {get_number(v[0], path + "/0"), get_number(v[1], path + "/1"),
          get_number(v[2], path + "/2")};
}

}  // namespace

nlohmann::json camera_json(const Camera& c) {
  const ScreenFrame& f = c.frame;
  return {{"kind", "drc camera"},
          {"projection", "parallel"},
          {"direction", c.direction},
          {"up", c.up},
          {"width", f.width},
          {"height", f.height},
          {"zoom", f.zoom},
          {"pan", {f.pan[0], f.pan[1]}},
          {"extent", f.extent},
          {"center_offset", f.center_offset},
          {"spacing", c.spacing},
          {"background", c.background},
          {"supersample", c.supersample}};
}

Camera camera_from_json(const nlohmann::json& root) {
  const bool record = root.is_object() && root.contains("camera") && !root.contains("kind");
  const nlohmann::json& j = record ? root["camera"] : root;
  const std::string base = record ? "/camera" : "";
  if (!j.is_object()) throw ConfigError(base.empty() ? "/" : base, "expected a camera object");
  JsonObject o(j, base);
  Camera c;
  if (get_string(o.at("kind"), o.path("kind")) != "drc camera") {
    throw ConfigError(o.path("kind"), "expected \"drc camera\"");
  }
  if (get_string(o.at("projection"), o.path("projection")) != "parallel") {
    throw ConfigError(o.path("projection"), "only parallel projection (FR rays are parallel)");
  }
  const nlohmann::json& d = o.at("direction");
  if (!d.is_array() || d.size() != 3) throw ConfigError(o.path("direction"), "expected 3 integers");
  for (int i = 0; i < 3; ++i) {
    c.direction[i] = get_int(d[i], o.path("direction") + fmt::format("/{}", i));
  }
  c.up = get_vec3(o.at("up"), o.path("up"));
  const std::int64_t w = get_int(o.at("width"), o.path("width"));
  const std::int64_t h = get_int(o.at("height"), o.path("height"));
  if (w < 1 || w > 65536) throw ConfigError(o.path("width"), "must be in 1..65536");
  if (h < 1 || h > 65536) throw ConfigError(o.path("height"), "must be in 1..65536");
  c.frame.width = static_cast<int>(w);
  c.frame.height = static_cast<int>(h);
  c.frame.zoom = get_number(o.at("zoom"), o.path("zoom"));
  if (!(c.frame.zoom > 0)) throw ConfigError(o.path("zoom"), "must be > 0");
  const nlohmann::json& pan = o.at("pan");
  if (!pan.is_array() || pan.size() != 2) throw ConfigError(o.path("pan"), "expected 2 numbers");
  c.frame.pan[0] = get_number(pan[0], o.path("pan") + "/0");
  c.frame.pan[1] = get_number(pan[1], o.path("pan") + "/1");
  c.frame.extent = get_number(o.at("extent"), o.path("extent"));
  if (c.frame.extent < 0) throw ConfigError(o.path("extent"), "must be >= 0");
  c.frame.center_offset = get_vec3(o.at("center_offset"), o.path("center_offset"));
  c.spacing = get_vec3(o.at("spacing"), o.path("spacing"));
  c.background = get_vec3(o.at("background"), o.path("background"));
  for (double b : c.background) {
    if (b < 0 || b > 1) throw ConfigError(o.path("background"), "each component in [0, 1]");
  }
  const std::int64_t ss = get_int(o.at("supersample"), o.path("supersample"));
  if (ss < 1 || ss > 8) throw ConfigError(o.path("supersample"), "must be in 1..8");
  c.supersample = static_cast<int>(ss);
  o.finish();
  try {
    check_spacing(c.spacing);
    (void)View(Dims{1, 1, 1}, c.direction);  // zero or out-of-range directions refused here
  } catch (const std::invalid_argument& e) {
    throw ConfigError(base.empty() ? "/" : base, e.what());
  }
  return c;
}

Camera read_camera_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(fmt::format("cannot open camera file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(fmt::format("camera file '{}': not JSON ({})", path, e.what()));
  }
  try {
    return camera_from_json(j);
  } catch (const ConfigError& e) {
    throw std::invalid_argument(fmt::format("camera file '{}' at {}", path, e.what()));
  }
}

}  // namespace drc
