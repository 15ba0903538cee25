#include "harness/experiment/render_job.hpp"

#include <chrono>

#include "harness/experiment/record.hpp"
#include "harness/experiment/runner.hpp"
#include "harness/render/cast.hpp"
#include "harness/verify/verify_frame.hpp"

namespace drc {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

RenderOutcome run_render_job(const Volume& volume, const RenderRequest& req) {
  const KernelInfo& kernel = *req.kernel;
  if (req.repeat < 1) throw std::invalid_argument("repeat must be >= 1");
  check_kernel_projection(kernel, req.params);
  check_effects(req.effects, req.params.projection);
  RenderOutcome out;
  if (req.supersample < 1) throw std::invalid_argument("supersample must be >= 1");
  out.view = std::make_unique<View>(volume.dims(), req.direction, req.spacing);
  const View& view = *out.view;
  const int ss = req.supersample;
  Screen fine;  // the screen the kernel renders: the shown one, s times finer when supersampled
  if (req.frame) {
    out.screen = make_screen(view, *req.frame, req.up);
    ScreenFrame f = *req.frame;
    f.width = out.screen.width * ss;
    f.height = out.screen.height * ss;
    fine = ss > 1 ? make_screen(view, f, req.up) : out.screen;
  } else {
    out.screen = make_screen(view, req.size, req.up);
    fine = ss > 1 ? make_screen(view, out.screen.width * ss, req.up) : out.screen;
  }
  const ThreadLimit limit(req.threads);
  // The kernel's per-volume preparation (fr_slice's slice layout) runs once, timed apart; frames
  // reuse it. prepare_s + first_frame_s is the time to the first image.
  const auto t_prepare = Clock::now();
  const std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, view, req.params);
  out.prepare_s = seconds_since(t_prepare);
  const KernelInput in{volume, view, fine, req.params, prepared.get()};

  // One Frame for every frame: its buffers (and the image stages' scratch) are kept, so a steady
  // frame allocates nothing.
  const auto t_first = Clock::now();
  render_frame(kernel, in, req.parallel, out.frame, nullptr, req.effects);  // warm-up
  out.first_frame_s = seconds_since(t_first);
  TimeSummary times;
  StageTimes stages;
  for (int i = 0; i < req.repeat; ++i) {
    const auto t0 = Clock::now();
    render_frame(kernel, in, req.parallel, out.frame, nullptr, req.effects, &stages);
    times.seconds.push_back(seconds_since(t0));
  }
  out.median_s = times.median();
  out.shown = ss > 1 ? box_downsample(out.frame.screen, ss) : out.frame.screen;

  FrameFacts facts = req.facts;
  facts.kernel = &kernel;
  facts.dims = volume.dims();
  facts.dtype = volume.dtype();
  facts.view = &view;
  facts.screen = &out.screen;
  facts.supersample = ss;
  facts.threads = req.threads;
  facts.parallel = req.parallel;
  facts.params = req.params;
  facts.effects = req.effects;
  facts.times = times;
  facts.stages = stages;
  facts.prepare_s = out.prepare_s;
  facts.first_frame_s = out.first_frame_s;
  facts.counters = out.frame.counters;
  out.record = frame_record(facts);
  if (req.verify) {
    const FrameVerdict verdict = verify_frame(kernel, in, req.parallel, &out.frame);
    add_verdict(out.record, verdict);
    if (!verdict.ok) out.failures.push_back(verdict.message);
  }
  return out;
}

}  // namespace drc
