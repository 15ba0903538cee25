// JSON records of frames, shared by `drc render --json` and the results files of `drc run`.
#pragma once
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"

namespace drc {

struct TimeSummary {
  std::vector<double> seconds;  // every repetition
  double median() const;
  double min() const;
  double max() const;
};

nlohmann::json view_json(const View& view);
nlohmann::json screen_json(const Screen& screen);
/// `rays.*` and `visits.tested/proven_empty/decided` of fr-lines.md §6 (one meaning each).
nlohmann::json counters_json(const Counters& c);
nlohmann::json time_json(const TimeSummary& t);

/// What one rendered frame was: the facts every frame record holds, whoever rendered it.
struct FrameFacts {
  const KernelInfo* kernel = nullptr;
  std::string source;  // VolumeSource::describe()
  Dims dims{};
  DType dtype = DType::u8;
  double load_s = 0;
  /// The file's voxel spacing and units, and whether the view applies it (LoadedVolume); recorded
  /// in `volume` when set.
  std::optional<Vec3> spacing;
  bool spacing_applied = false;
  std::string spacing_unit;
  const View* view = nullptr;
  std::string view_label;  // the config's view label, or how the direction was given
  std::optional<std::pair<double, double>> angles;  // azimuth, elevation (degrees), if given
  std::int64_t precision = 0;  // S, when the direction was quantized from a real one; else 0
  int threads = 0;             // the cap requested (0: all cores)
  ParallelOptions parallel;
  RenderParams params;
  ImageEffects effects;
  const Screen* screen = nullptr;  // the screen shown (before supersampling)
  int supersample = 1;
  TimeSummary times;
  std::int64_t iterations = 0;  // Google Benchmark's iterations per repetition (drc run)
  StageTimes stages;
  std::optional<double> prepare_s;
  double first_frame_s = 0;
  std::optional<double> cast_s;  // the cast alone, median over the timed frames (drc run)
  Counters counters;
  nlohmann::json camera;  // the replayable camera (drc render); null: none recorded
};

/// The one frame record of `drc run` (each case), `drc render --json` and MPI rendering: kernel,
/// source, dims, volume (dtype, load_s), view (label, direction, the FR set-up of fr-lines §1),
/// precision, threads (requested) and threads_used, grain, partitioner, threshold,
/// early_termination, skip, the kernel's own parameters (step, refine), screen, time, effects,
/// stages_s, prepare_s, first_frame_s, cast_s, rays and visits. Callers add their own blocks (id,
/// scene, verify, accuracy, images, mpi).
nlohmann::json frame_record(const FrameFacts& f);

/// The machine and build: compiler, flags, build type, CPU, cores, oneTBB version, host, date.
nlohmann::json machine_context();

}  // namespace drc
