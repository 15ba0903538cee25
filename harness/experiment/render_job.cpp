#include "harness/experiment/render_job.hpp"

#include <chrono>

#include "harness/experiment/record.hpp"
#include "harness/render/cast.hpp"
#include "harness/verify/pixel_verify.hpp"
#include "harness/verify/projection_verify.hpp"
#include "harness/verify/verify.hpp"

namespace drc {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The untimed pass: visits per voxel and the invariants of the kernel's index space; adds the
// verdicts to the record's visits block and returns what failed.
std::vector<std::string> verify_render(const KernelInfo& kernel, const KernelInput& in,
                                       const RenderRequest& req, const Frame& timed,
                                       nlohmann::json& visits_json) {
  std::vector<std::string> failures;
  VisitCounts visits(in.volume.voxel_count());
  const Frame checked = render_frame(kernel, in, req.parallel, &visits);
  const bool rays = kernel.space == IndexSpace::rays;
  const RenderParams& params = in.params;
  VisitReport report =
      rays && params.projection == Projection::first_hit
          ? verify_fr(in.volume, in.view, params, checked.rays, visits, kernel.name)
          : visit_histogram(visits);
  if (rays && params.projection != Projection::first_hit) {
    // mip, xray, composite: the same rays in another order, the exact visit set, mass.
    report.first_bad = verify_projection(kernel, in, req.parallel, checked.rays, visits, report);
    visits_json["projection_checks"] = projection_checks(params);
    visits_json["verified"] = report.first_bad.empty();
  }
  add_verification(visits_json, report, params.early_termination);
  if (!report.ok() || !report.first_bad.empty()) failures.push_back(report.first_bad);
  if (kernel.space == IndexSpace::pixels) {  // the timed trial's screen, replayed ray by ray
    const PixelReport pixels = verify_pixels(kernel, in, timed.screen);
    visits_json["pixel_invariants"] = pixel_report_json(pixels);
    if (!pixels.ok()) failures.push_back(pixels.first_bad);
  }
  return failures;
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

  nlohmann::json& rec = out.record;
  rec["kernel"] = kernel.name;
  rec["direction"] = req.direction;
  rec["threshold"] = req.params.threshold;
  rec["early_termination"] = req.params.early_termination;
  rec["skip"] = skip_name(req.params);
  rec["threads"] = active_threads();
  rec["grain"] = req.parallel.grain;
  rec["partitioner"] = partitioner_name(req.parallel.partitioner);
  rec["view"] = view_json(view);
  rec["screen"] = screen_json(out.screen);
  rec["time"] = time_json(times);
  rec["effects"] = effects_json(req.params, req.effects, stages);
  rec["stages_s"] = stages_json(stages);
  rec["prepare_s"] = out.prepare_s;
  rec["first_frame_s"] = out.first_frame_s;
  const nlohmann::json counts = counters_json(out.frame.counters);
  rec["rays"] = counts["rays"];
  rec["visits"] = counts["visits"];
  for (const auto& [key, value] : req.extra.items()) rec[key] = value;
  if (req.verify) out.failures = verify_render(kernel, in, req, out.frame, rec["visits"]);
  return out;
}

}  // namespace drc
