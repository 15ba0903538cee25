#include "harness/experiment/render_job.hpp"

#include <chrono>

#include "harness/experiment/record.hpp"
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
  out.view = std::make_unique<View>(volume.dims(), req.direction);
  const View& view = *out.view;
  out.screen = make_screen(view, req.size, req.up);
  const ThreadLimit limit(req.threads);
  // The kernel's per-volume preparation (fr_slice's slice layout) runs once, timed apart; frames
  // reuse it. prepare_s + first_frame_s is the time to the first image.
  const auto t_prepare = Clock::now();
  const std::shared_ptr<const void> prepared = prepare_kernel(kernel, volume, view, req.params);
  out.prepare_s = seconds_since(t_prepare);
  const KernelInput in{volume, view, out.screen, req.params, prepared.get()};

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

  FrameFacts facts = req.facts;
  facts.kernel = &kernel;
  facts.dims = volume.dims();
  facts.dtype = volume.dtype();
  facts.view = &view;
  facts.screen = &out.screen;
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
