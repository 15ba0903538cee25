// Experiment configs: JSON that names a setup (scenes and their parameters) apart from sweep axes
// (kernels, dims, views, threads, grain, partitioner, precision S, early termination, threshold,
// raymarch step); every list expands into the cartesian product of cases. Every key that nothing
// reads is an error naming its JSON path, and so is a sweep axis that no selected kernel or
// projection reads; so is a wrong type or value. Each sweep axis is one row of a table in
// config.cpp (key, type and default, meaning, who reads it): the expansion, the refusal of unread
// axes and config_defaults() (`drc run --explain`, the README's key list) all come from it.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "harness/core/views.hpp"
#include "harness/io/json_reader.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/effects.hpp"
#include "harness/render/render.hpp"

namespace drc {

struct SceneSetup {
  std::string label;                // unique name used in case ids
  VolumeSource source;              // dims filled per case
  bool has_fixed_dims = false;      // raw files carry their own dims
  std::optional<double> threshold;  // overrides /sweep/threshold for this scene (iso-value)
  /// The projection the scene calls for: its "projection" key, else its kind's default
  /// (scene_default_projection: mip for clouds, xray for phantoms, first_hit for molecules/files).
  Projection projection = Projection::first_hit;
};

struct ViewSpec {
  std::string label;
  IVec3 direction{};  // explicit integer direction, or quantized from `unit` with S
  bool quantize = false;
  Vec3 unit{};  // float direction for presets and azimuth/elevation views
};

struct TimingSpec {
  int repetitions = 5;          // Google Benchmark repetitions, each one timed sample
  std::int64_t iterations = 1;  // fixed frames per repetition (the sample is their mean)
  double min_time_s = 0.0;      // > 0: Google Benchmark picks the iterations to reach this time
  double warmup_s = 0.0;        // Google Benchmark MinWarmUpTime (only with min_time_s)
  int max_repetitions = 5;      // adaptive: batches of `repetitions` up to this many samples
  int rounds = 1;               // passes over the cases, interleaved; samples merged per case
  double ci_fraction = 0.05;    // settled: 95 % interval of the median within this fraction
  // != 0: each case of a kernel with a preparation also measures the first image after a
  // threshold change, from the case's threshold + this to its own (record "threshold_change").
  double threshold_change = 0.0;
};

struct Case {
  std::size_t scene = 0;  // index into Config::scenes
  Dims dims{};
  std::string kernel;
  ViewSpec view;
  std::int64_t precision = kDefaultPrecision;
  int threads = 0;  // 0: all cores
  std::int64_t grain = 16;
  Partitioner partitioner = Partitioner::automatic;
  RenderParams params;
  ImageEffects effects;
  int size = 0;         // screen width = height in pixels; 0: one pixel per voxel of the diagonal
  int supersample = 1;  // per-pixel kernels: s x s rays per pixel, box-filtered
  bool projection_asked = false;  // the projection was named in /sweep/projection (not "scene")
  std::string id;                 // stable key: resume skips cases whose id is in the results file
  IVec3 direction() const;        // the integer direction actually used
};

struct Config {
  std::string experiment;
  std::string output;      // results file path (relative to the working directory)
  std::string images_dir;  // where per-case images go; empty: no images
  std::vector<SceneSetup> scenes;
  std::vector<Case> cases;
  TimingSpec timing;
  bool verify = true;  // run the shared verifier after each timed trial (untimed)
  bool accuracy =
      false;  // compare each frame with the analytic truth (harness/verify/ground_truth.hpp)
  std::uint64_t verify_max_voxels = std::uint64_t{1} << 25;  // skip verification above this
  nlohmann::json source;  // the config as read, recorded in the results file
};

/// Parses and validates; throws ConfigError (path + reason) on any problem.
Config parse_config(const nlohmann::json& j);
Config load_config(const std::string& path);

/// Every key with its default and meaning, as printed by `drc run --explain`.
std::string config_defaults();

}  // namespace drc
