// Options shared by the subcommands that render: where the volume comes from, the view, the
// screen, the kernel and its parameters, threading.
#pragma once
#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"

namespace drc::cli {

struct RenderOptions {
  std::string scene, volume, dims, dtype, dir, up, kernel = "fr_ray", partitioner = "auto";
  std::optional<double> azimuth, elevation;
  std::int64_t precision = 1024;
  std::uint64_t seed = 1;
  double threshold = 1.0;
  bool no_early_termination = false;
  int size = 0, threads = 0;
  std::int64_t grain = 16;
  double step = 0.5;
  bool no_refine = false;
  double max_memory_gib = 16;
  // Empty normals/shading/projection: the defaults of the projection (default_effects) and of
  // the scene (scene_default_projection). --effects KEY=VALUE,... sets the same keys.
  std::string normals, warp = "nearest", shading, projection, effects_spec, transfer;
  double attenuation = 0.0, opacity_threshold = 0.99;
  std::string format, resample, filter = "trilinear";
  std::string skip = "bbox,bricks";        // --skip: empty-space skipping switches (parse_skip)
  std::vector<std::string> volume_params;  // --param NAME=VALUE

  void add_volume(CLI::App* cmd);
  void add_view(CLI::App* cmd, bool direction);
  void add_kernel(CLI::App* cmd);

  VolumeSource volume_source() const;
  IVec3 direction() const;  // from --dir or --azimuth/--elevation with --precision
  Vec3 up_vector() const;
  RenderParams params() const;
  ParallelOptions parallel() const;
  ImageEffects effects() const;          // --normals, --warp, --shading (or --effects), checked
  Projection projection_choice() const;  // --projection (or --effects), else the scene's default
};

}  // namespace drc::cli
