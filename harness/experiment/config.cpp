#include "harness/experiment/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <optional>
#include <set>

#include "harness/core/kernel.hpp"
#include "harness/scenes/generators.hpp"
#include "harness/scenes/scene.hpp"

namespace drc {

namespace {

using nlohmann::json;

using Node = JsonObject;  // harness/io/json_reader.hpp

// An axis: a scalar or a list of scalars; each element read by `read`.
template <class T, class Read>
std::vector<T> axis(const json& v, const std::string& path, Read&& read) {
  std::vector<T> out;
  if (v.is_array()) {
    if (v.empty()) throw ConfigError(path, "empty list");
    for (std::size_t i = 0; i < v.size(); ++i)
      out.push_back(read(v[i], fmt::format("{}/{}", path, i)));
  } else {
    out.push_back(read(v, path));
  }
  return out;
}

Dims read_dims(const json& v, const std::string& path) {
  Dims d{};
  if (v.is_array()) {
    if (v.size() != 3) throw ConfigError(path, "dims are N or [X, Y, Z]");
    for (int i = 0; i < 3; ++i) d[i] = get_int(v[i], fmt::format("{}/{}", path, i));
  } else {
    const std::int64_t n = get_int(v, path);
    d = {n, n, n};
  }
  for (auto x : d) {
    if (x <= 0) throw ConfigError(path, fmt::format("dims must be positive, got {}", v.dump()));
    if (x > (1 << 16)) throw ConfigError(path, "dims above 65536 are not supported");
  }
  return d;
}

std::vector<Dims> read_dims_axis(const json& v, const std::string& path) {
  // A list of integers is a list of cubes; a list of 3-lists is a list of boxes; [X,Y,Z] alone
  // would be ambiguous, so a single box must be written [[X, Y, Z]].
  return axis<Dims>(v, path, read_dims);
}

std::vector<ViewSpec> read_views(const json& v, const std::string& path) {
  std::vector<ViewSpec> out;
  auto add_preset = [&](const std::string& name, const std::string& p) {
    try {
      // Presets are float directions re-quantized with each case's S.
      for (const NamedView& nv : preset_views(name, std::int64_t{1} << 40)) {
        ViewSpec s;
        s.label = name + "/" + nv.label;
        s.quantize = true;
        for (int i = 0; i < 3; ++i) s.unit[i] = static_cast<double>(nv.direction[i]);
        out.push_back(s);
      }
    } catch (const std::invalid_argument& e) {
      throw ConfigError(p, e.what());
    }
  };
  auto read_one = [&](const json& e, const std::string& p) {
    if (e.is_string()) {
      add_preset(e.get<std::string>(), p);
    } else if (e.is_array()) {
      if (e.size() != 3) throw ConfigError(p, "a direction is [DX, DY, DZ]");
      ViewSpec s;
      for (int i = 0; i < 3; ++i) s.direction[i] = get_int(e[i], fmt::format("{}/{}", p, i));
      if (s.direction == IVec3{0, 0, 0}) throw ConfigError(p, "the view direction is zero");
      s.label = fmt::format("dir({},{},{})", s.direction[0], s.direction[1], s.direction[2]);
      out.push_back(s);
    } else if (e.is_object()) {
      Node n(e, p);
      const auto az = axis<double>(n.at("azimuth"), n.path("azimuth"), get_number);
      const auto el = axis<double>(n.at("elevation"), n.path("elevation"), get_number);
      n.finish();
      for (double a : az) {
        for (double b : el) {
          ViewSpec s;
          s.label = fmt::format("az{}el{}", a, b);
          s.quantize = true;
          s.unit = direction_from_angles(a, b);
          out.push_back(s);
        }
      }
    } else {
      throw ConfigError(
          p, "a view is a preset name, [DX, DY, DZ] or {\"azimuth\": .., \"elevation\": ..}");
    }
  };
  if (v.is_array() && !(v.size() == 3 && v[0].is_number())) {
    if (v.empty()) throw ConfigError(path, "empty list");
    for (std::size_t i = 0; i < v.size(); ++i) read_one(v[i], fmt::format("{}/{}", path, i));
  } else {
    read_one(v, path);
  }
  return out;
}

// Long: one key of a scene entry after the other, each with its refusal and JSON path.
SceneSetup read_scene(const json& v, const std::string& path, std::uint64_t default_seed) {
  SceneSetup s;
  s.source.seed = default_seed;
  std::optional<Dims> n_resample;
  std::optional<Projection> declared_projection;
  if (v.is_string()) {
    s.source.scene = v.get<std::string>();
  } else {
    Node n(v, path);
    if (n.has("name")) s.source.scene = get_string(n.at("name"), n.path("name"));
    if (n.has("file")) s.source.file = get_string(n.at("file"), n.path("file"));
    if (n.has("seed")) {
      const std::int64_t seed = get_int(n.at("seed"), n.path("seed"));
      if (seed < 0) throw ConfigError(n.path("seed"), "seed must be >= 0");
      s.source.seed = static_cast<std::uint64_t>(seed);
    }
    if (n.has("dims")) {
      s.source.dims = read_dims(n.at("dims"), n.path("dims"));
      s.has_fixed_dims = true;
    }
    if (n.has("dtype")) {
      try {
        s.source.dtype = parse_dtype(get_string(n.at("dtype"), n.path("dtype")));
      } catch (const std::invalid_argument& e) {
        throw ConfigError(n.path("dtype"), e.what());
      }
    }
    if (n.has("label")) s.label = get_string(n.at("label"), n.path("label"));
    if (n.has("format")) s.source.format = get_string(n.at("format"), n.path("format"));
    if (n.has("threshold")) s.threshold = get_number(n.at("threshold"), n.path("threshold"));
    if (n.has("projection")) {
      try {
        declared_projection =
            parse_projection(get_string(n.at("projection"), n.path("projection")));
      } catch (const std::invalid_argument& e) {
        throw ConfigError(n.path("projection"), e.what());
      }
    }
    if (n.has("resample")) n_resample = read_dims(n.at("resample"), n.path("resample"));
    if (n.has("filter")) {
      const std::string f = get_string(n.at("filter"), n.path("filter"));
      try {
        s.source.filter = parse_filter(f);
      } catch (const std::invalid_argument& e) {
        throw ConfigError(n.path("filter"), e.what());
      }
    }
    if (n.has("params")) {
      Node params(n.at("params"), n.path("params"));
      const json& obj = n.at("params");
      for (auto it = obj.begin(); it != obj.end(); ++it) {
        const json& v = params.at(it.key());
        const std::string p = params.path(it.key());
        if (v.is_string()) {
          s.source.params[it.key()] = v.get<std::string>();
        } else if (v.is_number_integer()) {
          s.source.params[it.key()] = std::to_string(v.get<std::int64_t>());
        } else if (v.is_number()) {
          s.source.params[it.key()] = fmt::format("{}", get_number(v, p));
        } else if (v.is_boolean()) {
          s.source.params[it.key()] = v.get<bool>() ? "true" : "false";
        } else {
          throw ConfigError(p, "a parameter is a number, string or boolean");
        }
      }
      params.finish();
    }
    n.finish();
    if (s.source.scene.empty() == s.source.file.empty()) {
      throw ConfigError(path,
                        "a scene has exactly one of \"name\" (built-in) or \"file\" (raw volume)");
    }
    if (!s.source.file.empty()) {
      s.has_fixed_dims = true;
      const bool raw =
          s.source.format == "raw" || (s.source.format.empty() && s.source.file.size() > 4 &&
                                       s.source.file.substr(s.source.file.size() - 4) == ".raw");
      if (s.source.dims[0] == 0 && raw) {
        const RawSpec spec = parse_raw_name(s.source.file);
        if (!spec.found)
          throw ConfigError(path, "a raw file needs \"dims\" or an Open SciVis name");
        s.source.dims = spec.dims;
      }
    }
    if (n_resample) s.source.resample = *n_resample;
  }
  if (!s.source.scene.empty()) {
    bool known = find_generator(s.source.scene) != nullptr;
    for (const auto& info : scene_table()) known = known || s.source.scene == info.name;
    if (!known) {
      std::string names;
      for (const auto& info : scene_table())
        names += (names.empty() ? "" : ", ") + std::string(info.name);
      for (const auto& info : generator_table()) names += ", " + std::string(info.name);
      throw ConfigError(
          path, fmt::format("unknown scene '{}': known scenes are {}", s.source.scene, names));
    }
  }
  if (s.label.empty()) s.label = s.source.scene.empty() ? s.source.file : s.source.scene;
  s.projection = declared_projection.value_or(scene_default_projection(s.source.scene));
  return s;
}

// ---- The sweep axes: one table (key, type and default, meaning, who reads it) -----------------

using Setter = std::function<void(Case&)>;

// What parsing an axis gives: one setter per listed value (or the default's one setter).
struct AxisValues {
  std::vector<Setter> values;
  bool given = false;  // the config lists it
};

struct Context {
  const std::vector<SceneSetup>& scenes;
  Node& sweep;
};

struct SweepAxis {
  const char* key;      // /sweep/<key>
  const char* type;     // JSON type and default, as --explain prints them
  const char* doc;      // meaning; '\n' continues on the next line
  const char* readers;  // who reads it, in words, for the error on an axis nothing reads
  std::function<AxisValues(Context&)> read;
  bool (*reads)(const Case&, const SceneSetup&);  // nullptr: every case
  bool unread_default;  // cases that do not read it take `fallback`, not the first value
  Setter fallback;
};

const KernelInfo& kernel_of(const Case& c) {
  return find_kernel(c.kernel);
}

template <class T, class Read, class Set>
AxisValues read_axis(Context& ctx, const char* key, T def, Read&& read, Set&& set) {
  AxisValues out;
  std::vector<T> values{def};
  if (ctx.sweep.has(key)) {
    out.given = true;
    values = axis<T>(ctx.sweep.at(key), ctx.sweep.path(key), read);
  }
  for (const auto& v : values) out.values.push_back([v = T(v), set](Case& c) { set(c, v); });
  return out;
}

auto int_in(std::int64_t lo, std::int64_t hi) {
  return [lo, hi](const json& v, const std::string& p) {
    const std::int64_t x = get_int(v, p);
    if (x < lo || x > hi) throw ConfigError(p, fmt::format("must be in [{}, {}]", lo, hi));
    return x;
  };
}
auto number_from(double lo) {
  return [lo](const json& v, const std::string& p) {
    const double x = get_number(v, p);
    if (x < lo) throw ConfigError(p, fmt::format("must be >= {}", lo));
    return x;
  };
}
template <class Parse>
auto parsed(Parse parse) {
  return [parse](const json& v, const std::string& p) {
    try {
      return parse(get_string(v, p));
    } catch (const std::invalid_argument& e) {
      throw ConfigError(p, e.what());
    }
  };
}

bool reads_rays(const Case& c, const SceneSetup&) {
  return kernel_of(c).space == IndexSpace::rays;
}
bool reads_pixels(const Case& c, const SceneSetup&) {
  return kernel_of(c).space == IndexSpace::pixels;
}

// In expansion order: the cartesian product nests them in this order (scene, dims, kernel and
// view outermost), so case order and ids are stable.
// Long by design: the table itself, one entry per axis (splitting it would scatter the one place).
std::vector<SweepAxis> sweep_axes() {
  std::vector<SweepAxis> a;
  a.push_back({"precision", "int | list, 1024", "S for float directions (presets, angles)",
               "views given as presets or angles",
               [](Context& x) {
                 return read_axis<std::int64_t>(x, "precision", kDefaultPrecision,
                                                int_in(1, std::int64_t{1} << 40),
                                                [](Case& c, std::int64_t v) { c.precision = v; });
               },
               [](const Case& c, const SceneSetup&) { return c.view.quantize; }, false, nullptr});
  a.push_back({"threads", "int | list, 0", "oneTBB threads, 0 = all cores", "",
               [](Context& x) {
                 return read_axis<std::int64_t>(
                     x, "threads", 0, int_in(0, 4096),
                     [](Case& c, std::int64_t v) { c.threads = static_cast<int>(v); });
               },
               nullptr, false, nullptr});
  a.push_back({"grain", "int | list, 16", "blocked_range2d grain", "",
               [](Context& x) {
                 return read_axis<std::int64_t>(x, "grain", 16, int_in(1, std::int64_t{1} << 30),
                                                [](Case& c, std::int64_t v) { c.grain = v; });
               },
               nullptr, false, nullptr});
  a.push_back({"partitioner", "str | list, \"auto\"", "auto | simple | static", "",
               [](Context& x) {
                 return read_axis<Partitioner>(x, "partitioner", Partitioner::automatic,
                                               parsed(parse_partitioner),
                                               [](Case& c, Partitioner v) { c.partitioner = v; });
               },
               nullptr, false, nullptr});
  a.push_back({"early_termination", "bool | list, true", "false = visit all", "",
               [](Context& x) {
                 return read_axis<bool>(x, "early_termination", true, get_bool,
                                        [](Case& c, bool v) { c.params.early_termination = v; });
               },
               nullptr, false, nullptr});
  a.push_back({"threshold", "num | list, 1",
               "voxel is object iff value >= threshold (a scene's own\n\"threshold\" wins)", "",
               [](Context& x) {
                 const std::vector<SceneSetup>* scenes = &x.scenes;
                 return read_axis<double>(
                     x, "threshold", 1.0, number_from(-1e30), [scenes](Case& c, double v) {
                       c.params.threshold = (*scenes)[c.scene].threshold.value_or(v);
                     });
               },
               nullptr, false, nullptr});
  a.push_back(
      {"step", "num | list, 0.5", "raymarch step h (voxel units)", "kernels that march",
       [](Context& x) {
         return read_axis<double>(x, "step", 0.5, number_from(1e-6),
                                  [](Case& c, double v) { c.params.step = v; });
       },
       [](const Case& c, const SceneSetup&) { return (kernel_of(c).reads & kReadsStep) != 0; },
       false, nullptr});
  a.push_back(
      {"refine", "bool | list, true", "raymarch bisection of the iso-crossing",
       "kernels that refine the iso-crossing",
       [](Context& x) {
         return read_axis<bool>(x, "refine", true, get_bool,
                                [](Case& c, bool v) { c.params.refine = v; });
       },
       [](const Case& c, const SceneSetup&) { return (kernel_of(c).reads & kReadsRefine) != 0; },
       false, nullptr});
  a.push_back({"size", "int | list, 0", "screen width = height; 0 = the volume diagonal", "",
               [](Context& x) {
                 return read_axis<std::int64_t>(
                     x, "size", 0, int_in(0, 1 << 14),
                     [](Case& c, std::int64_t v) { c.size = static_cast<int>(v); });
               },
               nullptr, false, nullptr});
  a.push_back(
      {"projection", "str | list, \"scene\"",
       "first_hit | mip | xray | composite, or \"scene\":\nthe scene's \"projection\", else its "
       "kind's default\n(drc datasets: mip for cloud and marschner_lobb,\nxray for shepp_logan "
       "and ramp, else first_hit);\na kernel that cannot serve one is an error",
       "",
       [](Context& x) {
         const std::vector<SceneSetup>* scenes = &x.scenes;
         auto parse = [](const json& v, const std::string& p) -> std::optional<Projection> {
           const std::string name = get_string(v, p);
           if (name == "scene") return std::nullopt;
           try {
             return parse_projection(name);
           } catch (const std::invalid_argument& e) {
             throw ConfigError(p, std::string(e.what()) + ", or scene");
           }
         };
         return read_axis<std::optional<Projection>>(
             x, "projection", std::nullopt, parse, [scenes](Case& c, std::optional<Projection> v) {
               c.params.projection = v.value_or((*scenes)[c.scene].projection);
               c.projection_asked = v.has_value();
             });
       },
       nullptr, false, nullptr});
  a.push_back({"normals", "str | list",
               "forward | central (z-buffer), gradient, none;\ndefault forward for first_hit, "
               "else none",
               "kernels that do not compute their own normals",
               [](Context& x) {
                 auto set = [](Case& c, std::optional<NormalMode> v) {
                   c.effects.normals = v.value_or(default_effects(c.params.projection).normals);
                 };
                 return read_axis<std::optional<NormalMode>>(
                     x, "normals", std::nullopt,
                     parsed([](const std::string& s) -> std::optional<NormalMode> {
                       return parse_normal_mode(s);
                     }),
                     set);
               },
               [](const Case& c, const SceneSetup&) { return !kernel_of(c).computes_normals; },
               false, nullptr});
  a.push_back({"warp", "str | list, nearest", "nearest | bilinear (ray-space kernels)",
               "ray-space kernels",
               [](Context& x) {
                 return read_axis<Warp>(x, "warp", Warp::nearest, parsed(parse_warp),
                                        [](Case& c, Warp v) { c.effects.warp = v; });
               },
               reads_rays, false, nullptr});
  a.push_back({"fr_depth", "str | list, centre",
               "centre | entry: FR first-hit depth at the hit\nvoxel's centre or the ray's entry "
               "into it",
               "ray-space kernels in first_hit",
               [](Context& x) {
                 return read_axis<FrDepth>(x, "fr_depth", FrDepth::centre, parsed(parse_fr_depth),
                                           [](Case& c, FrDepth v) { c.effects.fr_depth = v; });
               },
               [](const Case& c, const SceneSetup& s) {
                 return reads_rays(c, s) && c.params.projection == Projection::first_hit;
               },
               true, [](Case& c) { c.effects.fr_depth = FrDepth::centre; }});
  a.push_back({"shading", "str | list",
               "lambert | grey | none; default per projection:\nlambert for first_hit, grey for "
               "mip and xray,\nnone for composite",
               "",
               [](Context& x) {
                 auto set = [](Case& c, std::optional<Shading> v) {
                   c.effects.shading = v.value_or(default_effects(c.params.projection).shading);
                 };
                 return read_axis<std::optional<Shading>>(
                     x, "shading", std::nullopt,
                     parsed([](const std::string& s) -> std::optional<Shading> {
                       return parse_shading(s);
                     }),
                     set);
               },
               nullptr, false, nullptr});
  a.push_back(
      {"attenuation", "num | list, 0", "xray: mu per voxel of depth (0 = exact sum)",
       "the xray projection",
       [](Context& x) {
         return read_axis<double>(x, "attenuation", 0.0, number_from(0.0),
                                  [](Case& c, double v) { c.params.attenuation = v; });
       },
       [](const Case& c, const SceneSetup&) { return c.params.projection == Projection::xray; },
       true, [](Case& c) { c.params.attenuation = 0.0; }});
  a.push_back({"opacity_threshold", "num | list, 0.99",
               "composite: early termination once A >= this", "the composite projection",
               [](Context& x) {
                 return read_axis<double>(
                     x, "opacity_threshold", RenderParams{}.opacity_threshold, number_from(1e-9),
                     [](Case& c, double v) { c.params.opacity_threshold = v; });
               },
               [](const Case& c, const SceneSetup&) {
                 return c.params.projection == Projection::composite;
               },
               false, nullptr});
  a.push_back({"transfer_function", "str",
               "composite: \"v:r:g:b:a;...\" (default: a ramp\nover the volume's value range)",
               "the composite projection",
               [](Context& x) {
                 AxisValues out;
                 TransferFunction transfer;  // empty: the default ramp (complete_params)
                 if (x.sweep.has("transfer_function")) {
                   out.given = true;
                   const std::string path = x.sweep.path("transfer_function");
                   try {
                     transfer =
                         parse_transfer_function(get_string(x.sweep.at("transfer_function"), path));
                     transfer.check();
                   } catch (const std::invalid_argument& e) {
                     throw ConfigError(path, e.what());
                   }
                 }
                 out.values.push_back([transfer](Case& c) { c.params.transfer = transfer; });
                 return out;
               },
               [](const Case& c, const SceneSetup&) {
                 return c.params.projection == Projection::composite;
               },
               false, nullptr});
  a.push_back({"supersample", "int | list, 1", "s x s rays per pixel (per-pixel kernels)",
               "per-pixel kernels",
               [](Context& x) {
                 return read_axis<std::int64_t>(
                     x, "supersample", 1, int_in(1, 8),
                     [](Case& c, std::int64_t v) { c.supersample = static_cast<int>(v); });
               },
               reads_pixels, true, [](Case& c) { c.supersample = 1; }});
  a.push_back(
      {"skip", "str | list,\n\"bbox,bricks\"",
       "empty-space skipping (first_hit) of the kernels\nthat have it: none | "
       "bbox | bricks |\nbbox,bricks; the image is the same,\nvisits.proven_empty counts "
       "it",
       "kernels with empty-space skipping",
       [](Context& x) {
         return read_axis<std::string>(
             x, "skip", "bbox,bricks", parsed([](const std::string& s) {
               RenderParams p;
               parse_skip(s, p);
               return s;
             }),
             [](Case& c, const std::string& v) { parse_skip(v, c.params); });
       },
       [](const Case& c, const SceneSetup&) { return (kernel_of(c).reads & kReadsSkip) != 0; },
       false, nullptr});
  return a;
}

// ---- The other keys, for --explain ----------------------------------------------------------

struct KeyDoc {
  const char* path;
  const char* type;
  const char* doc;
};

const std::vector<KeyDoc>& top_keys() {
  static const std::vector<KeyDoc> keys = {
      {"/experiment", "string, required", "name of the experiment"},
      {"/output", "string", "results file; default results/<experiment>.json"},
      {"/images", "string", "folder for per-case shaded PNGs; default none"},
      {"/setup/seed", "integer >= 0, 1", "seed of random scenes without their own"},
      {"/setup/scenes", "list, required",
       "each \"name\" or {\"name\"|\"file\", \"seed\", \"dims\",\n\"dtype\", \"format\", "
       "\"params\", \"threshold\",\n\"projection\", \"label\", \"resample\", \"filter\"}: "
       "built-in\nscenes and generators (drc datasets) or\nvolume files (raw dims and dtype "
       "from the Open\nSciVis name when absent)"},
      {"/sweep/kernels", "list, required", "kernel names (drc list)"},
      {"/sweep/dims", "N | [N..] | [[X,Y,Z]..]",
       "volume sizes of built-in scenes; required\nunless every scene is a file"},
      {"/sweep/views", "required",
       "preset name (\"paper12\", \"axes6\"), [DX,DY,DZ],\n{\"azimuth\": [..], \"elevation\": "
       "[..]}, or a list"},
  };
  return keys;
}

const std::vector<KeyDoc>& tail_keys() {
  static const std::vector<KeyDoc> keys = {
      {"/accuracy", "bool, false",
       "metrics against the analytic truth (built-in\nsphere scenes, molecules, marschner_lobb)"},
      {"/timing/repetitions", "int >= 1, 5", "Google Benchmark repetitions (timed samples)"},
      {"/timing/iterations", "int >= 1, 1",
       "fixed frames per repetition; the first frame of a\ncase (recorded as first_frame_s) is "
       "the warm-up"},
      {"/timing/min_time_s", "number > 0", "instead of iterations: Google Benchmark picks them"},
      {"/timing/warmup_s", "number >= 0, 0", "Google Benchmark MinWarmUpTime (with min_time_s)"},
      {"/timing/max_repetitions", "int >= rounds x\nrepetitions, = that",
       "adaptive repetitions: more batches of\n`repetitions` until the 95 % interval of "
       "the\nmedian "
       "is within ci_fraction of it, at most this\nmany samples; a case that never settles is "
       "noisy"},
      {"/timing/rounds", "int >= 1, 1",
       "passes over the cases to measure, each taking\none batch of `repetitions` per case in "
       "config\norder; a case's samples from every pass make\none record, so its interval sees "
       "the host\ndrift over the whole run; adaptation follows\nthe last pass"},
      {"/timing/ci_fraction", "number in (0, 1],\n0.05",
       "half-width of the median's interval, as a\nfraction of the median, that counts as settled"},
      {"/timing/threshold_change", "number, 0 (off)",
       "also time the first image after a threshold\nchange: the kernel's preparation made at "
       "the\ncase's threshold + this is kept, then the\npreparation and one frame at the case's "
       "own\n(record threshold_change; kernels with a\npreparation only)"},
      {"/verify", "bool, true", "shared verifier after each trial (untimed)"},
      {"/verify_max_voxels", "int, 33554432", "no verification for larger volumes"},
  };
  return keys;
}

// Who reads an axis, in words, with the registry's names of the kernels that do.
std::string readers_of(const SweepAxis& ax) {
  std::string r = ax.readers;
  const unsigned bit = std::string(ax.key) == "step"     ? kReadsStep
                       : std::string(ax.key) == "refine" ? kReadsRefine
                       : std::string(ax.key) == "skip"   ? kReadsSkip
                                                         : 0u;
  if (bit != 0) r += ": " + kernels_reading(bit);
  return r;
}

// One key as --explain prints it: path, type and default (wrapped at '\n'), the meaning.
void explain_key(std::string& out, const std::string& path, const std::string& type,
                 const std::string& doc, const std::string& readers) {
  auto lines = [](const std::string& s) {
    std::vector<std::string> v;
    std::size_t b = 0;
    for (std::size_t e; (e = s.find('\n', b)) != std::string::npos; b = e + 1)
      v.push_back(s.substr(b, e - b));
    v.push_back(s.substr(b));
    return v;
  };
  std::vector<std::string> t = lines(type), d = lines(doc);
  if (!readers.empty()) d.push_back("read by " + readers);
  for (std::size_t i = 0; i < std::max(t.size(), d.size()); ++i) {
    const std::string p = i == 0 ? path : "";
    const std::string ti = i < t.size() ? t[i] : "";
    const std::string di = i < d.size() ? d[i] : "";
    std::string line = fmt::format("{:<24} {:<20} {}", p, ti, di);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
}

// ---- Reading the parts of a config ----------------------------------------------------------

void read_top(Config& cfg, Node& root) {
  cfg.experiment = get_string(root.at("experiment"), "/experiment");
  if (cfg.experiment.empty() || cfg.experiment.find('/') != std::string::npos) {
    throw ConfigError("/experiment", "must be a non-empty name without '/'");
  }
  cfg.output = root.has("output") ? get_string(root.at("output"), "/output")
                                  : "results/" + cfg.experiment + ".json";
  if (root.has("images")) cfg.images_dir = get_string(root.at("images"), "/images");
  if (root.has("verify")) cfg.verify = get_bool(root.at("verify"), "/verify");
  if (root.has("accuracy")) cfg.accuracy = get_bool(root.at("accuracy"), "/accuracy");
  if (root.has("verify_max_voxels")) {
    const auto v = get_int(root.at("verify_max_voxels"), "/verify_max_voxels");
    if (v < 0) throw ConfigError("/verify_max_voxels", "must be >= 0");
    cfg.verify_max_voxels = static_cast<std::uint64_t>(v);
  }
}

void read_setup(Config& cfg, Node& root) {
  if (!root.has("setup")) throw ConfigError("/setup", "required");
  Node setup(root.at("setup"), "/setup");
  std::uint64_t seed = 1;
  if (setup.has("seed")) {
    const auto s = get_int(setup.at("seed"), "/setup/seed");
    if (s < 0) throw ConfigError("/setup/seed", "must be >= 0");
    seed = static_cast<std::uint64_t>(s);
  }
  if (!setup.has("scenes")) throw ConfigError("/setup/scenes", "required");
  const json& scenes = setup.at("scenes");
  if (!scenes.is_array() || scenes.empty())
    throw ConfigError("/setup/scenes", "expected a non-empty list");
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    cfg.scenes.push_back(read_scene(scenes[i], fmt::format("/setup/scenes/{}", i), seed));
  }
  setup.finish();
}

void read_timing(Config& cfg, Node& root) {
  if (!root.has("timing")) return;
  Node t(root.at("timing"), "/timing");
  TimingSpec& s = cfg.timing;
  if (t.has("repetitions")) {
    s.repetitions = static_cast<int>(get_int(t.at("repetitions"), "/timing/repetitions"));
    if (s.repetitions < 1 || s.repetitions > 1000)
      throw ConfigError("/timing/repetitions", "must be in [1, 1000]");
  }
  if (t.has("rounds")) {
    s.rounds = static_cast<int>(get_int(t.at("rounds"), "/timing/rounds"));
    if (s.rounds < 1 || s.rounds > 100) throw ConfigError("/timing/rounds", "must be in [1, 100]");
  }
  // Every round takes one batch of `repetitions`: at least rounds x repetitions samples.
  const int least = s.rounds * s.repetitions;
  s.max_repetitions = least;
  if (t.has("max_repetitions")) {
    s.max_repetitions =
        static_cast<int>(get_int(t.at("max_repetitions"), "/timing/max_repetitions"));
    if (s.max_repetitions < least || s.max_repetitions > 1000) {
      throw ConfigError("/timing/max_repetitions",
                        s.rounds > 1
                            ? fmt::format("must be in [rounds x repetitions = {}, 1000]", least)
                            : fmt::format("must be in [repetitions = {}, 1000]", least));
    }
  }
  if (least > 1000) throw ConfigError("/timing/rounds", "rounds x repetitions must be <= 1000");
  if (t.has("ci_fraction")) {
    s.ci_fraction = get_number(t.at("ci_fraction"), "/timing/ci_fraction");
    if (!(s.ci_fraction > 0 && s.ci_fraction <= 1))
      throw ConfigError("/timing/ci_fraction", "must be in (0, 1]");
  }
  if (t.has("threshold_change")) {
    s.threshold_change = get_number(t.at("threshold_change"), "/timing/threshold_change");
    if (!std::isfinite(s.threshold_change))
      throw ConfigError("/timing/threshold_change", "must be a finite number");
  }
  if (t.has("warmup_s")) {
    s.warmup_s = get_number(t.at("warmup_s"), "/timing/warmup_s");
    if (s.warmup_s < 0) throw ConfigError("/timing/warmup_s", "must be >= 0");
  }
  if (t.has("iterations")) {
    s.iterations = get_int(t.at("iterations"), "/timing/iterations");
    if (s.iterations < 1) throw ConfigError("/timing/iterations", "must be >= 1");
  }
  if (t.has("min_time_s")) {
    s.min_time_s = get_number(t.at("min_time_s"), "/timing/min_time_s");
    if (s.min_time_s <= 0) throw ConfigError("/timing/min_time_s", "must be > 0");
    if (t.has("iterations"))
      throw ConfigError("/timing/min_time_s", "give either iterations or min_time_s, not both");
  }
  if (s.warmup_s > 0 && s.min_time_s <= 0) {
    throw ConfigError("/timing/warmup_s",
                      "Google Benchmark warms up only with adaptive iterations: give min_time_s "
                      "too (with fixed iterations the untimed first frame is the warm-up)");
  }
  t.finish();
}

// The outer axes: kernels, dims and views (scene and dims outermost so one volume serves a run
// of cases).
std::vector<Case> outer_cases(const Config& cfg, Node& sw) {
  if (!sw.has("kernels")) throw ConfigError("/sweep/kernels", "required");
  const auto kernels = axis<std::string>(sw.at("kernels"), "/sweep/kernels",
                                         [](const json& v, const std::string& p) {
                                           std::string name = get_string(v, p);
                                           try {
                                             find_kernel(name);
                                           } catch (const std::invalid_argument& e) {
                                             throw ConfigError(p, e.what());
                                           }
                                           return name;
                                         });
  bool all_files = true;
  for (const auto& s : cfg.scenes) all_files = all_files && s.has_fixed_dims;
  std::vector<Dims> dims_axis;
  if (sw.has("dims")) {
    dims_axis = read_dims_axis(sw.at("dims"), "/sweep/dims");
  } else if (!all_files) {
    throw ConfigError("/sweep/dims", "required for built-in scenes");
  }
  if (!sw.has("views")) throw ConfigError("/sweep/views", "required");
  const auto views = read_views(sw.at("views"), "/sweep/views");
  std::vector<Case> cases;
  for (std::size_t si = 0; si < cfg.scenes.size(); ++si) {
    const SceneSetup& scene = cfg.scenes[si];
    for (const Dims& dims : scene.has_fixed_dims ? std::vector<Dims>{scene.source.dims} : dims_axis)
      for (const auto& kernel : kernels)
        for (const ViewSpec& view : views) {
          Case c;
          c.scene = si;
          c.dims = dims;
          c.kernel = kernel;
          c.view = view;
          cases.push_back(c);
        }
  }
  return cases;
}

// A sweep past this many cases is refused (the largest in configs/ has ~3000): a few list values
// per axis multiply quickly, and a config must not take the memory or the time of the machine.
constexpr std::size_t kMaxExpandedCases = 100000;

// The cartesian product with one more axis. A case that does not read it takes the first listed
// value (or the axis's fallback), so it is not multiplied.
std::vector<Case> multiply(const std::vector<Case>& cases, const SweepAxis& ax,
                           const AxisValues& values, const std::vector<SceneSetup>& scenes,
                           bool& read) {
  std::vector<Case> out;
  for (const Case& c : cases) {
    if (out.size() > kMaxExpandedCases) {
      throw ConfigError("/sweep",
                        fmt::format("the sweep expands past {} cases", kMaxExpandedCases));
    }
    const bool reads = ax.reads == nullptr || ax.reads(c, scenes[c.scene]);
    read = read || reads;
    if (!reads) {
      Case d = c;
      (ax.unread_default ? ax.fallback : values.values.front())(d);
      out.push_back(std::move(d));
      continue;
    }
    for (const Setter& set : values.values) {
      Case d = c;
      set(d);
      out.push_back(std::move(d));
    }
  }
  return out;
}

// The stable key of a case: resume skips cases whose id is in the results file.
std::string case_id(const Case& c, const SceneSetup& scene) {
  const KernelInfo& info = find_kernel(c.kernel);
  const RenderParams& p = c.params;
  std::string id =
      fmt::format("{}|{}x{}x{}|{}|{}|S{}|t{}|g{}|{}|{}|thr{}", scene.label, c.dims[0], c.dims[1],
                  c.dims[2], c.kernel, c.view.label, c.view.quantize ? c.precision : 0, c.threads,
                  c.grain, partitioner_name(c.partitioner),
                  p.early_termination ? "first_hit" : "visit_all", p.threshold);
  if (info.reads & kReadsStep)
    id += fmt::format("|h{}|{}", p.step, p.refine ? "refine" : "norefine");
  if (c.size != 0) id += fmt::format("|px{}", c.size);
  if (c.effects.normals != NormalMode::zbuffer_forward && !info.computes_normals)
    id += fmt::format("|n{}", normal_mode_name(c.effects.normals));
  if (c.effects.warp != Warp::nearest && info.space == IndexSpace::rays)
    id += fmt::format("|w{}", warp_name(c.effects.warp));
  if (c.effects.shading != Shading::lambert)
    id += fmt::format("|s{}", shading_name(c.effects.shading));
  if (c.effects.fr_depth != FrDepth::centre)
    id += fmt::format("|d{}", fr_depth_name(c.effects.fr_depth));
  if (c.supersample != 1) id += fmt::format("|ss{}", c.supersample);
  if (p.projection != Projection::first_hit)
    id += fmt::format("|p{}", projection_name(p.projection));
  if (p.projection == Projection::xray && p.attenuation != 0.0)
    id += fmt::format("|mu{}", p.attenuation);
  if (p.projection == Projection::composite) id += fmt::format("|A{}", p.opacity_threshold);
  if (!(p.skip_bbox && p.skip_bricks)) id += "|skip-" + skip_name(p);
  return id;
}

// What a single case can get wrong: effects its projection refuses, a projection its kernel
// cannot serve, a direction outside the exact range.
void check_case(const Case& c, const SceneSetup& scene, bool normals_given, bool shading_given) {
  try {
    check_effects(c.effects, c.params.projection);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(normals_given   ? "/sweep/normals"
                      : shading_given ? "/sweep/shading"
                                      : "/sweep/projection",
                      e.what());
  }
  try {
    RenderParams checked = c.params;
    if (checked.transfer.points.empty()) checked.transfer = default_transfer_function(1.0);
    check_kernel_projection(find_kernel(c.kernel), checked);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(c.projection_asked ? "/sweep/projection" : "/sweep/kernels",
                      fmt::format("{} (scene {})", e.what(), scene.label));
  }
  if (c.dims[0] > 0) {
    try {
      (void)View(c.dims, c.direction());
    } catch (const std::invalid_argument& e) {
      throw ConfigError("/sweep/views", fmt::format("{}: {}", c.view.label, e.what()));
    }
  }
}

void expand_sweep(Config& cfg, Node& root) {
  if (!root.has("sweep")) throw ConfigError("/sweep", "required");
  Node sw(root.at("sweep"), "/sweep");
  std::vector<Case> cases = outer_cases(cfg, sw);
  Context ctx{cfg.scenes, sw};
  const std::vector<SweepAxis> axes = sweep_axes();
  std::vector<AxisValues> values;
  values.reserve(axes.size());
  for (const SweepAxis& ax : axes) values.push_back(ax.read(ctx));
  sw.finish();
  const SweepAxis* unread = nullptr;  // the first axis given that no case reads
  for (std::size_t i = 0; i < axes.size(); ++i) {
    bool read = false;
    cases = multiply(cases, axes[i], values[i], cfg.scenes, read);
    if (values[i].given && !read && unread == nullptr) unread = &axes[i];
  }
  auto given = [&](const char* key) {
    for (std::size_t i = 0; i < axes.size(); ++i)
      if (std::string(axes[i].key) == key) return values[i].given;
    return false;
  };
  std::set<std::string> ids;  // "scene" and the scene's projection named explicitly are one case
  for (Case& c : cases) {
    const SceneSetup& scene = cfg.scenes[c.scene];
    check_case(c, scene, given("normals"), given("shading"));
    c.id = case_id(c, scene);
    if (ids.insert(c.id).second) cfg.cases.push_back(std::move(c));
  }
  // An axis that no selected kernel or projection reads would be silently dropped: refuse it.
  if (unread != nullptr) {
    throw ConfigError(fmt::format("/sweep/{}", unread->key),
                      fmt::format("no case of this sweep reads {} (it is read by {})", unread->key,
                                  readers_of(*unread)));
  }
}

}  // namespace

IVec3 Case::direction() const {
  return view.quantize ? quantize_direction(view.unit, precision) : view.direction;
}

std::string config_defaults() {
  std::string out = "drc run CONFIG.json -- config keys (JSON paths), defaults and meaning\n\n";
  for (const KeyDoc& k : top_keys()) explain_key(out, k.path, k.type, k.doc, "");
  for (const SweepAxis& ax : sweep_axes())
    explain_key(out, fmt::format("/sweep/{}", ax.key), ax.type, ax.doc,
                ax.reads ? readers_of(ax) : "");
  for (const KeyDoc& k : tail_keys()) explain_key(out, k.path, k.type, k.doc, "");
  return out;
}

Config parse_config(const json& j) {
  Config cfg;
  cfg.source = j;
  Node root(j, "");
  read_top(cfg, root);
  read_setup(cfg, root);
  read_timing(cfg, root);
  expand_sweep(cfg, root);
  root.finish();
  return cfg;
}

Config load_config(const std::string& path) {
  return parse_config(read_json_file(path));  // strict: no FIFO, no duplicate keys
}

}  // namespace drc
