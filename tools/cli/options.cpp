#include "tools/cli/options.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "harness/core/views.hpp"
#include "harness/io/camera_file.hpp"
#include "harness/io/transfer_files.hpp"

namespace drc::cli {

namespace {

constexpr const char* kValidatorName = "drc-range";

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

template <class T>
bool parse_int_text(const std::string& text, T& out) {
  const std::string t = trimmed(text);
  const char* first = t.data();
  const char* last = t.data() + t.size();
  if (first != last && *first == '+') ++first;
  if (first == last) return false;
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last;
}

std::string range_text(double lo, double hi) {
  return fmt::format("[{}, {}]", lo, hi);
}

}  // namespace

double parse_number(const std::string& text, const std::string& what, double lo, double hi) {
  const std::string t = trimmed(text);
  const char* first = t.data();
  const char* last = t.data() + t.size();
  if (first != last && *first == '+') ++first;
  double v = 0;
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (first == last || ec != std::errc() || ptr != last || !std::isfinite(v)) {
    throw std::invalid_argument(
        fmt::format("{}: '{}' is not a finite number in {}", what, text, range_text(lo, hi)));
  }
  if (v < lo || v > hi) {
    throw std::invalid_argument(
        fmt::format("{}: {} is outside {}", what, text, range_text(lo, hi)));
  }
  return v;
}

std::int64_t parse_integer(const std::string& text, const std::string& what, std::int64_t lo,
                           std::int64_t hi) {
  std::int64_t v = 0;
  if (!parse_int_text(text, v) || v < lo || v > hi) {
    throw std::invalid_argument(
        fmt::format("{}: '{}' is not an integer in [{}, {}]", what, text, lo, hi));
  }
  return v;
}

CLI::Validator integer_in(std::int64_t lo, std::int64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        std::int64_t v = 0;
        if (!parse_int_text(text, v) || v < lo || v > hi) {
          return fmt::format("'{}' is not an integer in [{}, {}]", text, lo, hi);
        }
        return "";
      },
      fmt::format("INT in [{}, {}]", lo, hi), kValidatorName);
}

CLI::Validator unsigned_in(std::uint64_t lo, std::uint64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        std::uint64_t v = 0;
        if (trimmed(text).rfind('-', 0) == 0 || !parse_int_text(text, v) || v < lo || v > hi) {
          return fmt::format("'{}' is not an integer in [{}, {}]", text, lo, hi);
        }
        return "";
      },
      fmt::format("UINT in [{}, {}]", lo, hi), kValidatorName);
}

CLI::Validator number_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        try {
          parse_number(text, "value", lo, hi);
        } catch (const std::invalid_argument&) {
          return fmt::format("'{}' is not a finite number in {}", text, range_text(lo, hi));
        }
        return "";
      },
      fmt::format("NUMBER in {}", range_text(lo, hi)), kValidatorName);
}

namespace {

// A text option that must not be empty when given (--size '' would silently mean the default).
CLI::Validator non_empty() {
  return CLI::Validator(
      [](std::string& text) -> std::string { return text.empty() ? "an empty value" : ""; },
      "");  // no description: --help shows the option's type alone
}

}  // namespace

void check_numeric_options(const CLI::App& app) {
  for (const CLI::Option* o : app.get_options()) {
    const std::string type = o->get_type_name();
    const bool numeric = type.find("INT") != std::string::npos ||
                         type.find("FLOAT") != std::string::npos ||
                         type.find("NUMBER") != std::string::npos;
    if (!numeric || o->get_expected_max() == 0) continue;
    bool ok = false;
    try {
      ok = const_cast<CLI::Option*>(o)->get_validator(kValidatorName) != nullptr;
    } catch (const CLI::OptionNotFound&) {
      ok = false;
    }
    if (!ok) {
      throw std::logic_error(fmt::format("{} {}: a numeric option without a range validator",
                                         app.get_name(), o->get_name()));
    }
  }
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    check_numeric_options(*sub);
  }
}

void RenderOptions::add_volume(CLI::App* cmd) {
  cmd->add_option("--scene", scene,
                  "Built-in scene or generator (drc list): c60, molecule, spheres, marschner_lobb, "
                  "shepp_logan, checkerboard, ramp, cloud");
  cmd->add_option("--volume", volume,
                  "Raw volume file, x fastest; dims and dtype from a name like "
                  "head_256x256x128_uint8.raw or from --dims/--dtype");
  cmd->add_option("--dims", dims, "N or X,Y,Z: scene size, or the raw file's dims");
  cmd->add_option("--dtype", dtype, "Raw voxel type: uint8, uint16, float32");
  cmd->add_option("--seed", seed, "Seed of random scenes")
      ->capture_default_str()
      ->check(unsigned_in(0, UINT64_MAX));
  cmd->add_option("--max-memory", max_memory_gib, "Refuse volumes larger than this many GiB")
      ->capture_default_str()
      ->check(number_in(1e-6, 1048576));
  cmd->add_option("--format", format,
                  "Volume file format: raw, nrrd, nifti, pdb, xyz (default: from the extension, "
                  "else the content)");
  cmd->add_option(
      "--param", volume_params,
      "NAME=VALUE parameter of a generator or molecule loader, repeatable (drc datasets)");
  cmd->add_option("--resample", resample, "Resample the volume to N or X,Y,Z");
  cmd->add_option("--spacing", spacing,
                  "Voxel size SX,SY,SZ (or one value) in world units: raw files have none (1); "
                  "replaces a NRRD/NIfTI file's spacing");
  cmd->add_option("--filter", filter, "Resampling filter: nearest, trilinear, box")
      ->capture_default_str();
}

void RenderOptions::add_view(CLI::App* cmd, bool with_direction) {
  if (with_direction) {
    cmd->add_option("--dir", dir, "Integer direction of travel DX,DY,DZ (the paper's C - O)");
    cmd->add_option("--azimuth", azimuth, "Camera azimuth in degrees (instead of --dir)")
        ->check(number_in(-1e6, 1e6));
    cmd->add_option("--elevation", elevation, "Camera elevation in degrees (instead of --dir)")
        ->check(number_in(-1e6, 1e6));
  }
  cmd->add_option("--precision", precision, "S: float directions become round(S * u / max|u|)")
      ->capture_default_str()
      ->check(integer_in(1, std::int64_t{1} << 50));
  cmd->add_option("--size", size_text,
                  "Screen W or WxH pixels (default: square, one pixel per smallest voxel across "
                  "the volume's diagonal)")
      ->check(non_empty());
  cmd->add_option("--up", up, "Up vector UX,UY,UZ orienting the screen (default 0,0,1)");
  cmd->add_option("--zoom", zoom, "Magnification: the field of view is the diagonal / zoom")
      ->capture_default_str()
      ->check(number_in(1e-6, 1e6));
  cmd->add_option("--pan", pan, "PX,PY: move the view centre right and up, in world units")
      ->check(non_empty());
  cmd->add_flag("--fit", fit, "Frame the box of the voxels >= threshold (then --zoom, --pan)");
  cmd->add_option("--supersample", supersample,
                  "S: S x S rays per pixel, box filtered (1..8; the shown image, depth and "
                  "normals are the filtered ones)")
      ->capture_default_str()
      ->check(integer_in(1, 8));
  cmd->add_option("--background", background,
                  "R,G,B in [0, 1]: colour of missed pixels in the PNG (default 0,0,0)")
      ->check(non_empty());
  if (with_direction) {
    cmd->add_option("--eye", eye,
                    "EX,EY,EZ: eye point in world coordinates (spacing x voxel index); with "
                    "--look-at (default the volume centre) it gives the direction: projection "
                    "is parallel, FR rays are parallel lines")
        ->check(non_empty());
    cmd->add_option("--look-at", look_at,
                    "LX,LY,LZ: world point at the screen centre (default the volume centre)")
        ->check(non_empty());
    cmd->add_option("--camera", camera_file,
                    "Replay a camera: a file of --save-camera or a render's --json record; sets "
                    "direction, up, size, zoom, pan, fit and background")
        ->check(non_empty());
  }
}

void RenderOptions::add_kernel(CLI::App* cmd) {
  cmd->add_option("--kernel", kernel, "Kernel name (drc list)")->capture_default_str();
  cmd->add_option("--threshold", threshold, "A voxel is object iff value >= threshold")
      ->capture_default_str()
      ->check(number_in(-1e300, 1e300));
  cmd->add_flag("--no-early-termination", no_early_termination,
                "Walk every ray to its exit (visit all)");
  cmd->add_option("--skip", skip,
                  "Empty-space skipping (first_hit, fr_slice): none, bbox (occupied box), bricks "
                  "(max grid), bbox,bricks; the image is the same, visits.proven_empty counts what "
                  "was proven empty untested")
      ->capture_default_str();
  cmd->add_option("--threads", threads, "Cap oneTBB's threads (default: all cores)")
      ->check(integer_in(0, kMaxThreads));
  cmd->add_option("--grain", grain, "Grain of the 2D blocked range")
      ->capture_default_str()
      ->check(integer_in(1, kMaxGrain));
  cmd->add_option("--partitioner", partitioner, "auto, simple or static")->capture_default_str();
  cmd->add_option("--step", step, "raymarch: step h in voxel units")
      ->capture_default_str()
      ->check(number_in(1e-6, 1e6));
  cmd->add_flag("--no-refine", no_refine, "raymarch: no bisection of the iso-crossing");
  cmd->add_option("--projection", projection,
                  "What each ray computes: first_hit, mip (maximum), xray (sum), composite "
                  "(emission-absorption); default: the scene's (cloud mip, shepp_logan xray, "
                  "molecules first_hit)");
  cmd->add_option("--attenuation", attenuation,
                  "xray: mu, sum of v * exp(-mu t) with t the depth along the ray (0: plain sum)")
      ->capture_default_str()
      ->check(number_in(0, 1e6));
  cmd->add_option("--transfer-function", transfer,
                  "composite: control points value:r:g:b:alpha;... linear in between, a preset "
                  "on the volume's range (grey, bone, skin, viridis, magma, coolwarm) or a "
                  "ParaView colour map .json (RGBPoints, optional opacity Points) rescaled to "
                  "the volume's range (default: a ramp over the volume's range)");
  cmd->add_option("--opacity-threshold", opacity_threshold,
                  "composite: stop a ray once its opacity reaches this (> 1: never)")
      ->capture_default_str()
      ->check(number_in(1e-300, 1e300));
  cmd->add_option(
      "--normals", normals,
      "Normal estimate: forward|central (z-buffer differences), gradient (volume), none "
      "(default: central for first_hit, none for the other projections)");
  cmd->add_option("--warp", warp, "Ray image to screen: nearest or bilinear")
      ->capture_default_str();
  cmd->add_option("--fr-depth", fr_depth,
                  "FR first-hit depth on the screen: centre (the hit voxel's centre, half an FR "
                  "step behind the surface on average) or entry (the ray's entry into it)")
      ->capture_default_str();
  cmd->add_option("--shading", shading,
                  "lambert (headlight), phong (ambient + diffuse + Blinn-Phong specular, "
                  "headlight), grey (normalized value map) or none (hit mask; "
                  "composite: its colour); default: lambert for first_hit, grey for mip/xray, "
                  "none for composite");
  cmd->add_option("--effects", effects_spec,
                  "The same keys in one list: projection=P,normals=N,warp=W,shading=S,"
                  "attenuation=MU,opacity_threshold=T,transfer_function=TF; a stage not named "
                  "gets the projection's default, a stage set to none does not run");
}

VolumeSource RenderOptions::volume_source() const {
  VolumeSource src;
  src.scene = scene;
  src.file = volume;
  if (!dims.empty()) src.dims = parse_dims(dims);
  if (!dtype.empty()) src.dtype = parse_dtype(dtype);
  src.seed = seed;
  if (!(max_memory_gib > 0)) throw std::invalid_argument("--max-memory must be positive");
  src.max_bytes = static_cast<std::uint64_t>(max_memory_gib * 1073741824.0);
  if (!scene.empty() && dims.empty()) throw std::invalid_argument("--scene needs --dims");
  src.format = format;
  for (const auto& p : volume_params) parse_param(p, src.params);
  if (!resample.empty()) src.resample = parse_dims(resample);
  src.filter = parse_filter(filter);
  if (!spacing.empty()) src.spacing = parse_spacing(spacing);
  src.on_note = [](const std::string& note) {
    std::fprintf(stderr, "drc: note: %s\n", note.c_str());
  };
  return src;
}

IVec3 RenderOptions::direction(const Vec3& spacing) const {
  const bool angles = azimuth.has_value() || elevation.has_value();
  if (!dir.empty() && angles) {
    throw std::invalid_argument("give either --dir or --azimuth/--elevation, not both");
  }
  if (!dir.empty()) return grid_direction(parse_direction(dir), spacing, precision);
  if (angles) {
    return grid_direction(direction_from_angles(azimuth.value_or(0), elevation.value_or(0)),
                          spacing, precision);
  }
  throw std::invalid_argument("give a view: --dir DX,DY,DZ or --azimuth A --elevation E");
}

Vec3 RenderOptions::up_vector() const {
  if (up.empty()) return {0, 0, 0};
  const IVec3 u = parse_direction(up);
  if (u[0] == 0 && u[1] == 0 && u[2] == 0) throw std::invalid_argument("--up must not be zero");
  return {static_cast<double>(u[0]), static_cast<double>(u[1]), static_cast<double>(u[2])};
}

namespace {

std::vector<double> parse_numbers(const std::string& text, std::size_t count, const char* what) {
  std::vector<double> v;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, end - start);
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(x)) {
      throw std::invalid_argument(
          fmt::format("bad {} '{}': expected {} numbers separated by commas", what, text, count));
    }
    v.push_back(x);
    start = end + 1;
  }
  if (v.size() != count) {
    throw std::invalid_argument(
        fmt::format("bad {} '{}': expected {} numbers separated by commas", what, text, count));
  }
  return v;
}

Vec3 parse_vec3(const std::string& text, const char* what) {
  const auto v = parse_numbers(text, 3, what);
  return {v[0], v[1], v[2]};
}

}  // namespace

bool occupied_box(const Volume& volume, double threshold, Vec3& lo, Vec3& hi) {
  const Dims& n = volume.dims();
  std::int64_t l[3] = {n[0], n[1], n[2]}, h[3] = {-1, -1, -1};
  with_voxels(volume, [&](const auto* v) {
    std::uint64_t i = 0;
    for (std::int64_t z = 0; z < n[2]; ++z) {
      for (std::int64_t y = 0; y < n[1]; ++y) {
        for (std::int64_t x = 0; x < n[0]; ++x, ++i) {
          if (!(static_cast<double>(v[i]) >= threshold)) continue;
          const std::int64_t p[3] = {x, y, z};
          for (int a = 0; a < 3; ++a) {
            l[a] = std::min(l[a], p[a]);
            h[a] = std::max(h[a], p[a]);
          }
        }
      }
    }
  });
  if (h[0] < 0) return false;
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<double>(l[a]);
    hi[a] = static_cast<double>(h[a]);
  }
  return true;
}

void RenderOptions::screen_size(int& width, int& height) const {
  width = height = 0;
  if (!size_text.empty()) parse_screen_size(size_text, width, height);
  if (width > kMaxScreenSize || height > kMaxScreenSize) {
    throw std::invalid_argument(
        fmt::format("--size {}: at most {} pixels per side", size_text, kMaxScreenSize));
  }
}

ScreenFrame RenderOptions::screen_frame() const {
  ScreenFrame f;
  screen_size(f.width, f.height);
  if (!(zoom > 0) || !std::isfinite(zoom)) throw std::invalid_argument("--zoom must be > 0");
  f.zoom = zoom;
  if (!pan.empty()) {
    const auto p = parse_numbers(pan, 2, "--pan");
    f.pan[0] = p[0];
    f.pan[1] = p[1];
  }
  return f;
}

Vec3 RenderOptions::background_colour() const {
  if (background.empty()) return {0, 0, 0};
  const Vec3 b = parse_vec3(background, "--background");
  for (double v : b) {
    if (v < 0 || v > 1) throw std::invalid_argument("--background components must be in [0, 1]");
  }
  return b;
}

Camera RenderOptions::camera(const Volume& volume, const Vec3& spacing, double threshold) const {
  const bool angles = azimuth.has_value() || elevation.has_value();
  if (!camera_file.empty()) {
    if (!dir.empty() || angles || !eye.empty() || !look_at.empty() || !up.empty() ||
        !size_text.empty() || zoom != 1.0 || !pan.empty() || fit || !background.empty() ||
        supersample != 1) {
      throw std::invalid_argument(
          "--camera sets the view and the screen: give no --dir, --azimuth, --elevation, --eye, "
          "--look-at, --up, --size, --zoom, --pan, --fit, --background or --supersample with it");
    }
    Camera c = read_camera_file(camera_file);
    if (c.spacing != spacing) {
      throw std::invalid_argument(fmt::format(
          "camera file '{}' was made for voxel spacing {},{},{}; this volume's is {},{},{}",
          camera_file, c.spacing[0], c.spacing[1], c.spacing[2], spacing[0], spacing[1],
          spacing[2]));
    }
    return c;
  }
  Camera c;
  c.spacing = spacing;
  c.up = up_vector();
  if (supersample < 1 || supersample > 8) {
    throw std::invalid_argument("--supersample must be in 1..8");
  }
  c.supersample = supersample;
  c.frame = screen_frame();
  c.background = background_colour();
  const View centre_view(volume.dims(), {1, 0, 0}, spacing);
  const Vec3 centre = centre_view.to_world(centre_view.volume_center());
  Vec3 target = centre;
  if (!look_at.empty()) target = parse_vec3(look_at, "--look-at");
  if (!eye.empty()) {
    if (!dir.empty() || angles) {
      throw std::invalid_argument("give one of --dir, --azimuth/--elevation or --eye, not several");
    }
    const Vec3 e = parse_vec3(eye, "--eye");
    const Vec3 u{target[0] - e[0], target[1] - e[1], target[2] - e[2]};
    if (u[0] == 0 && u[1] == 0 && u[2] == 0) {
      throw std::invalid_argument("--eye equals the looked-at point: no direction");
    }
    c.direction = grid_direction(u, spacing, precision);
  } else {
    c.direction = direction(spacing);
  }
  if (!look_at.empty()) {
    for (int a = 0; a < 3; ++a) c.frame.center_offset[a] = target[a] - centre[a];
  }
  if (fit) {
    Vec3 lo{}, hi{};
    if (occupied_box(volume, threshold, lo, hi)) {
      const View view(volume.dims(), c.direction, spacing);
      const ScreenFrame asked = c.frame;
      c.frame = fit_frame(view, c.frame, c.up, lo, hi);
      c.frame.zoom = asked.zoom;
      c.frame.pan[0] = asked.pan[0];
      c.frame.pan[1] = asked.pan[1];
    } else {
      std::fprintf(stderr, "drc: note: --fit: no voxel >= the threshold, the whole volume shown\n");
    }
  }
  return c;
}

namespace {

// Merges --effects KEY=VALUE,... into the separate options; a key given both ways is an error.
struct EffectChoice {
  std::string projection, normals, warp, shading, transfer;
  std::optional<double> attenuation, opacity_threshold;
};
EffectChoice effect_choice(const RenderOptions& o) {
  EffectChoice e{o.projection, o.normals, "", o.shading, o.transfer, {}, {}};
  std::size_t start = 0;
  const std::string& spec = o.effects_spec;
  while (!spec.empty() && start <= spec.size()) {
    const std::size_t end = std::min(spec.find(',', start), spec.size());
    const std::string item = spec.substr(start, end - start);
    start = end + 1;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw std::invalid_argument(fmt::format("bad --effects item '{}': expected KEY=VALUE", item));
    }
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    auto set = [&](std::string& slot) {
      if (!slot.empty()) throw std::invalid_argument(fmt::format("effect '{}' given twice", key));
      slot = value;
    };
    auto number = [&](std::optional<double>& slot) {
      slot = parse_number(value, "--effects " + key, key == "attenuation" ? 0 : 1e-300,
                          key == "attenuation" ? 1e6 : 1e300);
    };
    if (key == "projection")
      set(e.projection);
    else if (key == "normals")
      set(e.normals);
    else if (key == "warp")
      set(e.warp);
    else if (key == "shading")
      set(e.shading);
    else if (key == "transfer_function")
      set(e.transfer);
    else if (key == "attenuation")
      number(e.attenuation);
    else if (key == "opacity_threshold")
      number(e.opacity_threshold);
    else {
      throw std::invalid_argument(fmt::format(
          "unknown effect '{}': expected projection, normals, warp, shading, attenuation, "
          "opacity_threshold or transfer_function",
          key));
    }
  }
  return e;
}

}  // namespace

Projection RenderOptions::projection_choice() const {
  const EffectChoice e = effect_choice(*this);
  if (!e.projection.empty()) return parse_projection(e.projection);
  return scene.empty() ? Projection::first_hit : scene_default_projection(scene);
}

RenderParams RenderOptions::params() const {
  RenderParams p;
  const EffectChoice e = effect_choice(*this);
  p.projection = projection_choice();
  p.attenuation = e.attenuation.value_or(attenuation);
  if (!(p.attenuation >= 0) || !std::isfinite(p.attenuation)) {
    throw std::invalid_argument("--attenuation must be finite and >= 0");
  }
  p.opacity_threshold = e.opacity_threshold.value_or(opacity_threshold);
  if (!(p.opacity_threshold > 0)) throw std::invalid_argument("--opacity-threshold must be > 0");
  if (!e.transfer.empty()) {
    if (e.transfer.find(':') != std::string::npos) {
      p.transfer = parse_transfer_function(e.transfer);
    } else if (!is_transfer_preset(e.transfer)) {
      std::ifstream probe(e.transfer);
      if (!probe) {
        throw std::invalid_argument(fmt::format(
            "unknown transfer function '{}': give value:r:g:b:alpha;..., a preset ({}) or a "
            "ParaView colour map .json file",
            e.transfer, fmt::join(transfer_preset_names(), ", ")));
      }
    }  // presets and files are resolved on the volume's range (resolve_transfer)
  }
  if (!std::isfinite(threshold)) throw std::invalid_argument("--threshold must be finite");
  p.threshold = threshold;
  p.early_termination = !no_early_termination;
  parse_skip(skip, p);
  if (!(step > 0) || !std::isfinite(step)) throw std::invalid_argument("--step must be > 0");
  p.step = step;
  p.refine = !no_refine;
  return p;
}

void RenderOptions::resolve_transfer(RenderParams& p, const Volume& volume) const {
  const EffectChoice e = effect_choice(*this);
  if (e.transfer.empty() || e.transfer.find(':') != std::string::npos) return;
  const auto [lo, hi] = volume.range();
  p.transfer = is_transfer_preset(e.transfer) ? transfer_preset(e.transfer, lo, hi)
                                              : read_paraview_colormap(e.transfer, lo, hi);
}

ImageEffects RenderOptions::effects() const {
  const EffectChoice c = effect_choice(*this);
  const Projection p = projection_choice();
  ImageEffects e = default_effects(p);
  if (p == Projection::first_hit) e.normals = NormalMode::zbuffer_central;  // the CLI's look
  if (!c.normals.empty()) e.normals = parse_normal_mode(c.normals);
  e.warp = parse_warp(c.warp.empty() ? warp : c.warp);
  e.fr_depth = parse_fr_depth(fr_depth);
  if (!c.shading.empty()) e.shading = parse_shading(c.shading);
  check_effects(e, p);
  return e;
}

ParallelOptions RenderOptions::parallel() const {
  ParallelOptions p;
  if (grain < 1) throw std::invalid_argument("--grain must be >= 1");
  if (threads < 0) throw std::invalid_argument("--threads must be >= 0");
  p.grain = grain;
  p.partitioner = parse_partitioner(partitioner);
  return p;
}

FrameFacts RenderOptions::frame_facts(const KernelInfo& k, const Dims& dims, DType dtype) const {
  FrameFacts f;
  f.kernel = &k;
  f.source = volume_source().describe();
  f.dims = dims;
  f.dtype = dtype;
  if (!camera_file.empty()) {
    f.view_label = fmt::format("camera {}", camera_file);
  } else if (!eye.empty()) {
    f.view_label = fmt::format("eye {} look-at {}", eye, look_at.empty() ? "centre" : look_at);
  } else if (dir.empty()) {
    f.angles = {azimuth.value_or(0), elevation.value_or(0)};
    f.view_label = fmt::format("azimuth {} elevation {}", f.angles->first, f.angles->second);
    f.precision = precision;
  } else {
    f.view_label = dir;
  }
  f.threads = threads;
  f.parallel = parallel();
  f.params = params();
  f.effects = effects();
  return f;
}

}  // namespace drc::cli
