// Options shared by the subcommands that render: where the volume comes from, the view, the
// screen, the kernel and its parameters, threading.
#pragma once
#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "harness/experiment/record.hpp"
#include "harness/io/volume_source.hpp"
#include "harness/render/render.hpp"

namespace drc::cli {

/// Bounds of the command line's counts: a screen of kMaxScreenSize^2 pixels (~9 GB of screen
/// buffers), more threads than any machine drc runs on, a grain past any screen.
inline constexpr std::int64_t kMaxScreenSize = 16384;
inline constexpr std::int64_t kMaxThreads = 4096;
inline constexpr std::int64_t kMaxGrain = std::int64_t{1} << 31;

/// The one check of every count and number on drc's command line. CLI11 runs a validator on the
/// text before converting it, so nothing wraps or saturates: "-1" for a count, 2^64, "1e999",
/// "inf" and "nan" are refused with the option's name and the range. Every numeric option of
/// every subcommand carries one (check_numeric_options enforces it at start-up).
CLI::Validator integer_in(std::int64_t lo, std::int64_t hi);
CLI::Validator unsigned_in(std::uint64_t lo, std::uint64_t hi);  // for the full uint64 range
CLI::Validator number_in(double lo, double hi);                  // finite, lo <= x <= hi
/// The same parses for numbers inside option values (--effects attenuation=MU, ...): LoadError-
/// free std::invalid_argument naming `what` on anything but a finite decimal number in range.
double parse_number(const std::string& text, const std::string& what, double lo, double hi);
std::int64_t parse_integer(const std::string& text, const std::string& what, std::int64_t lo,
                           std::int64_t hi);
/// Throws std::logic_error naming an option whose type is a number but which has none of the
/// validators above: a new option cannot forget its range.
void check_numeric_options(const CLI::App& app);

struct RenderOptions {
  std::string scene, volume, dims, dtype, dir, up, kernel = default_kernel().name,
                                                   partitioner = "auto";
  std::optional<double> azimuth, elevation;
  std::int64_t precision = 1024;
  std::uint64_t seed = 1;
  double threshold = 1.0;
  bool no_early_termination = false;
  int threads = 0;
  // Camera (parallel projection): --size W or WxH, --zoom, --pan PX,PY, --eye/--look-at (world
  // coordinates), --fit, --background R,G,B; --camera FILE replays a saved one.
  std::string size_text, pan, eye, look_at, background, camera_file;
  double zoom = 1.0;
  int supersample = 1;
  bool fit = false;
  std::int64_t grain = 16;
  double step = 0.5;
  bool no_refine = false;
  double max_memory_gib = 16;
  // Empty normals/shading/projection: the defaults of the projection (default_effects) and of
  // the scene (scene_default_projection). --effects KEY=VALUE,... sets the same keys.
  // The CLI's look (drc render, montage): first_hit gets central z-buffer normals and the bilinear
  // warp, the accuracy study's best FR normals (results/accuracy.md). Configs keep
  // forward/nearest, their recorded default.
  std::string normals, warp = "bilinear", shading, projection, effects_spec, transfer;
  std::string fr_depth = "centre";
  double attenuation = 0.0, opacity_threshold = 0.99;
  std::string format, resample, filter = "trilinear", spacing;
  std::string skip = "bbox,bricks";        // --skip: empty-space skipping switches (parse_skip)
  std::vector<std::string> volume_params;  // --param NAME=VALUE

  void add_volume(CLI::App* cmd);
  void add_view(CLI::App* cmd, bool direction);
  void add_kernel(CLI::App* cmd);

  VolumeSource volume_source() const;
  /// The grid direction from --dir or --azimuth/--elevation (world directions) with --precision,
  /// mapped through the volume's spacing (grid_direction).
  IVec3 direction(const Vec3& spacing = {1, 1, 1}) const;
  Vec3 up_vector() const;
  /// --size as width, height (0, 0 when not given); checked.
  void screen_size(int& width, int& height) const;
  /// --size, --zoom, --pan as a screen frame (no fit); checked.
  ScreenFrame screen_frame() const;
  /// --background (0,0,0 when not given); checked.
  Vec3 background_colour() const;
  /// The camera of this render: from --camera, else from the view and screen options, with the
  /// direction mapped through the volume's spacing and --fit framing the voxels >= threshold.
  Camera camera(const Volume& volume, const Vec3& spacing, double threshold) const;
  RenderParams params() const;
  ParallelOptions parallel() const;
  /// A transfer-function preset or colour map file of --transfer-function, on the volume's range.
  void resolve_transfer(RenderParams& p, const Volume& volume) const;
  ImageEffects effects() const;          // --normals, --warp, --shading (or --effects), checked
  Projection projection_choice() const;  // --projection (or --effects), else the scene's default
  /// The record's facts these options fix (kernel, source, view label, angles, precision, threads,
  /// effects); whoever renders adds the view, the screen and the measured ones.
  FrameFacts frame_facts(const KernelInfo& kernel, const Dims& dims, DType dtype) const;
};

/// The box of the voxels >= threshold (grid coordinates); false when there is none.
bool occupied_box(const Volume& volume, double threshold, Vec3& lo, Vec3& hi);

}  // namespace drc::cli
