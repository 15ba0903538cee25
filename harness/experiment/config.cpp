#include "harness/experiment/config.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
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

bool kernel_is_rays(const std::string& name) {
  return find_kernel(name).space == IndexSpace::rays;
}

}  // namespace

IVec3 Case::direction() const {
  return view.quantize ? quantize_direction(view.unit, precision) : view.direction;
}

std::string config_defaults() {
  return R"(drc run CONFIG.json -- config keys (JSON paths), defaults and meaning

/experiment              string, required     name of the experiment
/output                  string               results file; default results/<experiment>.json
/images                  string               folder for per-case shaded PNGs; default none
/setup/seed              integer >= 0, 1      seed of random scenes without their own
/setup/scenes            list, required       each "name" or {"name"|"file", "seed", "dims",
                                              "dtype", "format", "params", "threshold",
                                              "projection", "label"}: built-in
                                              scenes and generators (drc datasets) or
                                              volume files (raw dims and dtype from the Open
                                              SciVis name when absent)
/sweep/kernels           list, required       kernel names (drc list)
/sweep/dims              N | [N..] | [[X,Y,Z]..]  volume sizes of built-in scenes; required
                                              unless every scene is a file
/sweep/views             required             preset name ("paper12", "axes6"), [DX,DY,DZ],
                                              {"azimuth": [..], "elevation": [..]}, or a list
/sweep/threads           int | list, 0        oneTBB threads, 0 = all cores
/sweep/grain             int | list, 16       blocked_range2d grain
/sweep/partitioner       str | list, "auto"   auto | simple | static
/sweep/precision         int | list, 1024     S for float directions (presets, angles)
/sweep/early_termination bool | list, true    false = visit all
/sweep/skip              str | list,          empty-space skipping of fr_slice (first_hit):
                         "bbox,bricks"        none | bbox | bricks | bbox,bricks; the image is
                                              the same, visits.proven_empty counts it
/sweep/threshold         num | list, 1        voxel is object iff value >= threshold
/sweep/step              num | list, 0.5      raymarch step h (voxel units)
/sweep/refine            bool | list, true    raymarch bisection of the iso-crossing
/sweep/size              int | list, 0        screen width = height; 0 = the volume diagonal
/sweep/normals           str | list           forward | central (z-buffer), gradient, none;
                                              default forward for first_hit, else none
/sweep/warp              str | list, nearest  nearest | bilinear (ray-space kernels)
/sweep/fr_depth          str | list, centre   centre | entry: FR first-hit depth at the hit
                                              voxel's centre or the ray's entry into it
/sweep/shading           str | list           lambert | grey | none; default per projection:
                                              lambert for first_hit, grey for mip and xray,
                                              none for composite
/sweep/projection        str | list, "scene"  first_hit | mip | xray | composite, or "scene":
                                              the scene's "projection", else its kind's default
                                              (drc datasets: mip for cloud and marschner_lobb,
                                              xray for shepp_logan and ramp, else first_hit);
                                              a kernel that cannot serve one is an error
/sweep/attenuation       num | list, 0        xray: mu per voxel of depth (0 = exact sum)
/sweep/opacity_threshold num | list, 0.99     composite: early termination once A >= this
/sweep/transfer_function str                  composite: "v:r:g:b:a;..." (default: a ramp
                                              over the volume's value range)
/sweep/supersample       int | list, 1        s x s rays per pixel (per-pixel kernels)
/accuracy                bool, false          metrics against the analytic truth (built-in
                                              sphere scenes, molecules, marschner_lobb)
/timing/repetitions      int >= 1, 5          Google Benchmark repetitions (timed samples)
/timing/iterations       int >= 1, 1          fixed frames per repetition; the first frame of a
                                              case (recorded as first_frame_s) is the warm-up
/timing/min_time_s       number > 0           instead of iterations: Google Benchmark picks them
/timing/warmup_s         number >= 0, 0       Google Benchmark MinWarmUpTime (with min_time_s)
/timing/max_repetitions  int >= repetitions,  adaptive repetitions: more batches of
                         = repetitions        `repetitions` until the 95 % interval of the
                                              median is within ci_fraction of it, at most this
                                              many samples; a case that never settles is noisy
/timing/ci_fraction      number in (0, 1],    half-width of the median's interval, as a
                         0.05                 fraction of the median, that counts as settled
/verify                  bool, true           shared verifier after each trial (untimed)
/verify_max_voxels       int, 33554432        no verification for larger volumes
)";
}

// A sweep past this many cases is refused (the largest in configs/ has ~3000): a few list values
// per axis multiply quickly, and a config must not take the memory or the time of the machine.
constexpr std::size_t kMaxExpandedCases = 100000;

Config parse_config(const json& j) {
  Config cfg;
  cfg.source = j;
  Node root(j, "");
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

  if (root.has("timing")) {
    Node t(root.at("timing"), "/timing");
    if (t.has("repetitions")) {
      cfg.timing.repetitions =
          static_cast<int>(get_int(t.at("repetitions"), "/timing/repetitions"));
      if (cfg.timing.repetitions < 1 || cfg.timing.repetitions > 1000) {
        throw ConfigError("/timing/repetitions", "must be in [1, 1000]");
      }
    }
    cfg.timing.max_repetitions = cfg.timing.repetitions;
    if (t.has("max_repetitions")) {
      cfg.timing.max_repetitions =
          static_cast<int>(get_int(t.at("max_repetitions"), "/timing/max_repetitions"));
      if (cfg.timing.max_repetitions < cfg.timing.repetitions ||
          cfg.timing.max_repetitions > 1000) {
        throw ConfigError(
            "/timing/max_repetitions",
            fmt::format("must be in [repetitions = {}, 1000]", cfg.timing.repetitions));
      }
    }
    if (t.has("ci_fraction")) {
      cfg.timing.ci_fraction = get_number(t.at("ci_fraction"), "/timing/ci_fraction");
      if (!(cfg.timing.ci_fraction > 0 && cfg.timing.ci_fraction <= 1))
        throw ConfigError("/timing/ci_fraction", "must be in (0, 1]");
    }
    if (t.has("warmup_s")) {
      cfg.timing.warmup_s = get_number(t.at("warmup_s"), "/timing/warmup_s");
      if (cfg.timing.warmup_s < 0) throw ConfigError("/timing/warmup_s", "must be >= 0");
    }
    if (t.has("iterations")) {
      cfg.timing.iterations = get_int(t.at("iterations"), "/timing/iterations");
      if (cfg.timing.iterations < 1) throw ConfigError("/timing/iterations", "must be >= 1");
    }
    if (t.has("min_time_s")) {
      cfg.timing.min_time_s = get_number(t.at("min_time_s"), "/timing/min_time_s");
      if (cfg.timing.min_time_s <= 0) throw ConfigError("/timing/min_time_s", "must be > 0");
      if (t.has("iterations")) {
        throw ConfigError("/timing/min_time_s", "give either iterations or min_time_s, not both");
      }
    }
    if (cfg.timing.warmup_s > 0 && cfg.timing.min_time_s <= 0) {
      throw ConfigError("/timing/warmup_s",
                        "Google Benchmark warms up only with adaptive iterations: give min_time_s "
                        "too (with fixed iterations the untimed first frame is the warm-up)");
    }
    t.finish();
  }

  if (!root.has("sweep")) throw ConfigError("/sweep", "required");
  Node sw(root.at("sweep"), "/sweep");
  if (!sw.has("kernels")) throw ConfigError("/sweep/kernels", "required");
  const auto kernels = axis<std::string>(sw.at("kernels"), "/sweep/kernels",
                                         [](const json& v, const std::string& p) {
                                           const std::string name = get_string(v, p);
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
  auto ints = [&](const char* key, std::int64_t def, std::int64_t lo, std::int64_t hi) {
    if (!sw.has(key)) return std::vector<std::int64_t>{def};
    return axis<std::int64_t>(sw.at(key), sw.path(key), [&](const json& v, const std::string& p) {
      const std::int64_t x = get_int(v, p);
      if (x < lo || x > hi) throw ConfigError(p, fmt::format("must be in [{}, {}]", lo, hi));
      return x;
    });
  };
  auto bools = [&](const char* key, bool def) {
    if (!sw.has(key)) return std::vector<bool>{def};
    return axis<bool>(sw.at(key), sw.path(key), get_bool);
  };
  auto numbers = [&](const char* key, double def, double lo) {
    if (!sw.has(key)) return std::vector<double>{def};
    return axis<double>(sw.at(key), sw.path(key), [&](const json& v, const std::string& p) {
      const double x = get_number(v, p);
      if (x < lo) throw ConfigError(p, fmt::format("must be >= {}", lo));
      return x;
    });
  };
  const auto threads = ints("threads", 0, 0, 4096);
  const auto sizes = ints("size", 0, 0, 1 << 14);
  const auto supersamples = ints("supersample", 1, 1, 8);
  auto names = [&](const char* key, const char* def, auto&& parse) {
    using T = decltype(parse(std::string()));
    if (!sw.has(key)) return std::vector<T>{parse(std::string(def))};
    return axis<T>(sw.at(key), sw.path(key), [&](const json& v, const std::string& p) {
      try {
        return parse(get_string(v, p));
      } catch (const std::invalid_argument& e) {
        throw ConfigError(p, e.what());
      }
    });
  };
  const bool normals_given = sw.has("normals"), shading_given = sw.has("shading");
  const auto normal_modes = names("normals", "forward", parse_normal_mode);
  const auto warps = names("warp", "nearest", parse_warp);
  const auto fr_depths = names("fr_depth", "centre", parse_fr_depth);
  const auto shadings = names("shading", "lambert", parse_shading);
  const auto grains = ints("grain", 16, 1, std::int64_t{1} << 30);
  const auto precisions = ints("precision", kDefaultPrecision, 1, std::int64_t{1} << 40);
  const auto earlies = bools("early_termination", true);
  const auto skips = names("skip", "bbox,bricks", [](const std::string& v) {
    RenderParams p;
    parse_skip(v, p);
    return std::pair<bool, bool>{p.skip_bbox, p.skip_bricks};
  });
  const auto refines = bools("refine", true);
  const auto thresholds = numbers("threshold", 1.0, -1e30);
  const auto steps = numbers("step", 0.5, 1e-6);
  // Projections: "scene" (the default) is each scene's declared or default projection.
  std::vector<std::optional<Projection>> projection_axis{std::nullopt};
  if (sw.has("projection")) {
    projection_axis = axis<std::optional<Projection>>(
        sw.at("projection"), "/sweep/projection",
        [](const json& v, const std::string& p) -> std::optional<Projection> {
          const std::string name = get_string(v, p);
          if (name == "scene") return std::nullopt;
          try {
            return parse_projection(name);
          } catch (const std::invalid_argument& e) {
            throw ConfigError(p, std::string(e.what()) + ", or scene");
          }
        });
  }
  const auto attenuations = numbers("attenuation", 0.0, 0.0);
  const auto opacities = numbers("opacity_threshold", RenderParams{}.opacity_threshold, 1e-9);
  TransferFunction transfer;  // empty: the default ramp over the volume (complete_params)
  if (sw.has("transfer_function")) {
    try {
      transfer = parse_transfer_function(
          get_string(sw.at("transfer_function"), "/sweep/transfer_function"));
      transfer.check();
    } catch (const std::invalid_argument& e) {
      throw ConfigError("/sweep/transfer_function", e.what());
    }
  }
  std::vector<Partitioner> partitioners{Partitioner::automatic};
  if (sw.has("partitioner")) {
    partitioners = axis<Partitioner>(sw.at("partitioner"), "/sweep/partitioner",
                                     [](const json& v, const std::string& p) {
                                       try {
                                         return parse_partitioner(get_string(v, p));
                                       } catch (const std::invalid_argument& e) {
                                         throw ConfigError(p, e.what());
                                       }
                                     });
  }
  sw.finish();
  root.finish();

  // Cartesian product, scene and dims outermost so one volume serves a run of cases.
  std::set<std::string> case_ids;
  std::size_t expanded = 0;  // cases formed, duplicates included: bounds the work of a bad sweep
  for (std::size_t si = 0; si < cfg.scenes.size(); ++si) {
    const SceneSetup& scene = cfg.scenes[si];
    const std::vector<Dims> scene_dims =
        scene.has_fixed_dims ? std::vector<Dims>{scene.source.dims} : dims_axis;
    for (const Dims& dims : scene_dims) {
      for (const auto& kernel : kernels) {
        for (const ViewSpec& view : views) {
          for (std::size_t pi = 0; pi < precisions.size(); ++pi) {
            if (!view.quantize && pi > 0) continue;  // S only matters for float views
            const std::int64_t s = precisions[pi];
            for (auto th : threads) {
              for (auto g : grains) {
                for (auto part : partitioners) {
                  for (bool early : earlies) {
                    for (double thr :
                         scene.threshold ? std::vector<double>{*scene.threshold} : thresholds) {
                      const bool marches = kernel == "raymarch";
                      for (double step : marches ? steps : std::vector<double>{steps.front()}) {
                        for (bool refine : marches ? refines : std::vector<bool>{refines.front()}) {
                          for (auto size : sizes) {
                            for (const std::optional<Projection>& asked : projection_axis) {
                              const Projection proj = asked.value_or(scene.projection);
                              const ImageEffects fx_default = default_effects(proj);
                              const auto& nms = normals_given
                                                    ? normal_modes
                                                    : std::vector<NormalMode>{fx_default.normals};
                              const auto& shs = shading_given
                                                    ? shadings
                                                    : std::vector<Shading>{fx_default.shading};
                              for (NormalMode nm : find_kernel(kernel).computes_normals
                                                       ? std::vector<NormalMode>{nms.front()}
                                                       : nms) {
                                for (Warp wp : kernel_is_rays(kernel)
                                                   ? warps
                                                   : std::vector<Warp>{warps.front()}) {
                                  for (FrDepth fd :
                                       kernel_is_rays(kernel) && proj == Projection::first_hit
                                           ? fr_depths
                                           : std::vector<FrDepth>{FrDepth::centre}) {
                                    for (Shading sh : shs) {
                                      for (double mu : proj == Projection::xray
                                                           ? attenuations
                                                           : std::vector<double>{0.0}) {
                                        for (double opq :
                                             proj == Projection::composite
                                                 ? opacities
                                                 : std::vector<double>{opacities.front()}) {
                                          for (auto ss : kernel_is_rays(kernel)
                                                             ? std::vector<std::int64_t>{1}
                                                             : supersamples) {
                                            ImageEffects fx{nm, wp, sh, fd};
                                            try {
                                              check_effects(fx, proj);
                                            } catch (const std::invalid_argument& e) {
                                              throw ConfigError(normals_given ? "/sweep/normals"
                                                                : shading_given
                                                                    ? "/sweep/shading"
                                                                    : "/sweep/projection",
                                                                e.what());
                                            }
                                            Case c;
                                            c.params.projection = proj;
                                            c.params.attenuation = mu;
                                            c.params.opacity_threshold = opq;
                                            c.params.transfer = transfer;
                                            try {
                                              RenderParams checked = c.params;
                                              if (checked.transfer.points.empty())
                                                checked.transfer = default_transfer_function(1.0);
                                              check_kernel_projection(find_kernel(kernel), checked);
                                            } catch (const std::invalid_argument& e) {
                                              throw ConfigError(
                                                  asked ? "/sweep/projection" : "/sweep/kernels",
                                                  fmt::format("{} (scene {})", e.what(),
                                                              scene.label));
                                            }
                                            c.effects = fx;
                                            c.size = static_cast<int>(size);
                                            c.supersample = static_cast<int>(ss);
                                            c.scene = si;
                                            c.dims = dims;
                                            c.kernel = kernel;
                                            c.view = view;
                                            c.precision = s;
                                            c.threads = static_cast<int>(th);
                                            c.grain = g;
                                            c.partitioner = part;
                                            c.params.early_termination = early;
                                            c.params.threshold = thr;
                                            c.params.step = step;
                                            c.params.refine = refine;
                                            c.id = fmt::format(
                                                "{}|{}x{}x{}|{}|{}|S{}|t{}|g{}|{}|{}|thr{}",
                                                scene.label, dims[0], dims[1], dims[2], kernel,
                                                view.label, view.quantize ? s : 0, th, g,
                                                partitioner_name(part),
                                                early ? "first_hit" : "visit_all", thr);
                                            if (marches)
                                              c.id += fmt::format("|h{}|{}", step,
                                                                  refine ? "refine" : "norefine");
                                            if (size != 0) c.id += fmt::format("|px{}", size);
                                            const KernelInfo& info = find_kernel(kernel);
                                            if (nm != NormalMode::zbuffer_forward &&
                                                !info.computes_normals) {
                                              c.id += fmt::format("|n{}", normal_mode_name(nm));
                                            }
                                            if (wp != Warp::nearest &&
                                                info.space == IndexSpace::rays) {
                                              c.id += fmt::format("|w{}", warp_name(wp));
                                            }
                                            if (sh != Shading::lambert)
                                              c.id += fmt::format("|s{}", shading_name(sh));
                                            if (fd != FrDepth::centre)
                                              c.id += fmt::format("|d{}", fr_depth_name(fd));
                                            if (ss != 1) c.id += fmt::format("|ss{}", ss);
                                            if (proj != Projection::first_hit)
                                              c.id += fmt::format("|p{}", projection_name(proj));
                                            if (proj == Projection::xray && mu != 0.0)
                                              c.id += fmt::format("|mu{}", mu);
                                            if (proj == Projection::composite)
                                              c.id += fmt::format("|A{}", opq);
                                            if (dims[0] > 0) try {
                                                (void)View(dims, c.direction());
                                              } catch (const std::invalid_argument& e) {
                                                throw ConfigError(
                                                    "/sweep/views",
                                                    fmt::format("{}: {}", view.label, e.what()));
                                              }
                                            // "scene" and the scene's projection named explicitly
                                            // are one case. /sweep/skip: fr_slice only (no other
                                            // kernel skips empty space).
                                            for (std::size_t ki = 0;
                                                 ki < (kernel == "fr_slice" ? skips.size() : 1);
                                                 ++ki) {
                                              Case cs = c;
                                              cs.params.skip_bbox = skips[ki].first;
                                              cs.params.skip_bricks = skips[ki].second;
                                              if (!(cs.params.skip_bbox && cs.params.skip_bricks)) {
                                                cs.id += "|skip-" + skip_name(cs.params);
                                              }
                                              if (++expanded > kMaxExpandedCases) {
                                                throw ConfigError(
                                                    "/sweep",
                                                    fmt::format("the sweep expands past {} cases",
                                                                kMaxExpandedCases));
                                              }
                                              if (case_ids.insert(cs.id).second)
                                                cfg.cases.push_back(std::move(cs));
                                            }
                                          }
                                        }
                                      }
                                    }
                                  }
                                }
                              }
                            }
                          }
                        }
                      }
                    }
                  }
                }
              }
            }
          }
        }
      }
    }
  }
  return cfg;
}

Config load_config(const std::string& path) {
  return parse_config(read_json_file(path));  // strict: no FIFO, no duplicate keys
}

}  // namespace drc
