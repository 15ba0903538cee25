// One frame of one volume through one kernel, as `drc render` and the Python module `drc.render`
// make it: prepare (timed apart), a warm-up frame (the first image), `repeat` timed frames, the
// optional untimed verification pass, and the frame's JSON record. The caller owns the volume and
// every byte of output; this function writes nothing.
#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/core/screen.hpp"
#include "harness/core/view.hpp"
#include "harness/experiment/record.hpp"
#include "harness/render/effects.hpp"
#include "harness/render/render.hpp"

namespace drc {

struct RenderRequest {
  const KernelInfo* kernel = nullptr;
  RenderParams params;  // completed (complete_params) and checked against the kernel
  ParallelOptions parallel;
  ImageEffects effects;
  IVec3 direction{0, 0, 1};  // the grid direction the FR rays take (not re-quantized)
  Vec3 spacing{1, 1, 1};     // voxel size the view applies (world = spacing * grid)
  Vec3 up{0, 0, 0};          // zero: the screen's default up
  int size = 0;              // screen width = height; 0: the volume diagonal (without `frame`)
  /// The full framing (size W x H, zoom, pan, fitted extent); overrides `size` when set.
  std::optional<ScreenFrame> frame;
  int supersample = 1;  // s x s rays per shown pixel, box filtered into RenderOutcome::shown
  int threads = 0;      // oneTBB cap; 0: all cores
  int repeat = 1;       // timed frames after the warm-up
  bool verify = false;
  /// What the caller knows and the job does not (source, dims, dtype, load_s, view label, angles,
  /// precision); the job fills in the rest (kernel, view, screen, threads, parallel options,
  /// params, effects and everything measured) and builds the record from it (frame_record).
  FrameFacts facts;
};

struct RenderOutcome {
  std::unique_ptr<View> view;
  Screen screen;      // the screen shown
  Frame frame;        // the last timed frame (supersampled screen when supersample > 1)
  ScreenImage shown;  // the shown image: frame.screen, or its supersample box filter
  nlohmann::json record;
  double median_s = 0, prepare_s = 0, first_frame_s = 0;
  std::vector<std::string> failures;  // the verification failure (one line); empty: passed
};

/// Throws std::invalid_argument on a request the kernel refuses (before any work).
RenderOutcome run_render_job(const Volume& volume, const RenderRequest& request);

}  // namespace drc
