#include "harness/verify/verify_frame.hpp"

#include <fmt/format.h>

#include <chrono>

#include "harness/verify/pixel_verify.hpp"
#include "harness/verify/projection_verify.hpp"

namespace drc {

namespace {

// first_hit's counters against the per-voxel counts of the same pass: rays.rectangle is the
// rectangle, visits.tested and visits.proven_empty what the counts saw, and in visit-all mode
// every voxel of an exactly-once kernel decided (tested or proven empty).
std::string check_counters(const KernelInfo& kernel, const KernelInput& in, const Counters& c,
                           const VisitCounts& visits, const VisitReport& report) {
  const std::string what = fmt::format("kernel {} {}", kernel.name, in.view.describe());
  const std::uint64_t voxels = in.volume.voxel_count();
  if (c.rays_rectangle != static_cast<std::uint64_t>(in.view.ray_count()))
    return fmt::format("{}: rays.rectangle {} != {}", what, c.rays_rectangle, in.view.ray_count());
  std::uint64_t counted = 0;
  for (std::size_t v = 0; v < visits.size(); ++v) counted += visits[v];
  if (c.voxels_tested != counted || c.voxels_proven_empty != report.skipped) {
    return fmt::format(
        "{}: visits.tested {} != {} counted per voxel, or visits.proven_empty {} != {}", what,
        c.voxels_tested, counted, c.voxels_proven_empty, report.skipped);
  }
  const bool visit_all = !in.params.early_termination || !kernel.honours_early_termination;
  if (visit_all && kernel.exactly_once && c.voxels_decided() != voxels) {
    return fmt::format("{}: visits.tested {} + visits.proven_empty {} != {}", what, c.voxels_tested,
                       c.voxels_proven_empty, voxels);
  }
  return {};
}

// Ray-space kernels: the visit set and the ray image of the verify pass.
void check_rays(const KernelInfo& kernel, const KernelInput& in, const ParallelOptions& parallel,
                const Frame& checked, const VisitCounts& visits, FrameVerdict& v) {
  const RenderParams& params = in.params;
  if (params.projection == Projection::first_hit) {
    const VisitReport report =
        verify_fr(in.volume, in.view, params, checked.rays, visits, kernel.name);
    add_verification(v.visits, report, checked.counters);
    v.checks = "ray image == full-scan reference; visit set exact; counters == per-voxel counts";
    const std::string bad = check_counters(kernel, in, checked.counters, visits, report);
    if (!report.ok() || !bad.empty()) {
      v.ok = false;
      v.message = !report.first_bad.empty() ? report.first_bad
                  : !bad.empty()            ? bad
                                            : "verify_fr: " + kernel.name + " failed";
    }
    return;
  }
  // mip, xray, composite: the same rays in another order, the exact visit set, mass.
  VisitReport report;
  const std::string bad = verify_projection(kernel, in, parallel, checked.rays, visits, report);
  if (!bad.empty() && report.first_bad.empty()) report.first_bad = bad;
  add_verification(v.visits, report, checked.counters);
  v.checks = projection_checks(params);
  v.visits["projection_checks"] = v.checks;
  v.visits["verified"] = report.first_bad.empty();
  if (!report.first_bad.empty()) {
    v.ok = false;
    v.message = report.first_bad;
  }
}

// Per-pixel kernels: holes and repeats measured, every pixel's walk replayed and checked.
void check_pixels(const KernelInfo& kernel, const KernelInput& in, const ScreenImage& screen,
                  const Counters& counters, const VisitCounts& visits, FrameVerdict& v) {
  add_verification(v.visits, visit_histogram(visits), counters);
  const PixelReport pixels = verify_pixels(kernel, in, screen);
  v.visits["pixel_invariants"] = pixel_report_json(pixels);
  v.checks = "visit histogram (holes and repeats measured, not asserted); pixel invariants";
  if (!pixels.ok()) {
    v.ok = false;
    v.message = pixels.first_bad;
  }
}

}  // namespace

FrameVerdict verify_frame(const KernelInfo& kernel, const KernelInput& in,
                          const ParallelOptions& parallel, const Frame* timed) {
  const auto t0 = std::chrono::steady_clock::now();
  FrameVerdict v;
  VisitCounts visits(in.volume.voxel_count());
  const Frame checked = render_frame(kernel, in, parallel, &visits);
  if (kernel.space == IndexSpace::rays) {
    check_rays(kernel, in, parallel, checked, visits, v);
  } else {
    check_pixels(kernel, in, timed != nullptr ? timed->screen : checked.screen, checked.counters,
                 visits, v);
  }
  if (timed != nullptr) {
    v.checks += "; counters of the verify pass == timed pass";
    if (checked.counters != timed->counters && v.ok) {
      v.ok = false;
      v.message = "counters of the verification pass differ from the timed pass";
    }
  }
  v.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

namespace {
nlohmann::json histogram_json(const std::array<std::uint64_t, 4>& h) {
  return {{"0", h[0]}, {"1", h[1]}, {"2", h[2]}, {"3+", h[3]}};
}
}  // namespace

void add_verification(nlohmann::json& visits, const VisitReport& r, const Counters& counters) {
  // What the per-voxel histogram counts: voxel tests, or (kernels that test none) field samples
  // by the voxel that contains them.
  const bool sampled = counters.voxels_tested == 0 && counters.samples > 0;
  visits["histogram_of"] = sampled ? "samples" : "tests";
  visits["histogram"] = histogram_json(r.histogram);
  if (r.skipped > 0) {
    visits["decided_histogram"] = histogram_json(r.decided_histogram);
    visits["proven_empty_checked"] = r.skipped;  // voxels proven empty, each decided once
  }
  if (r.checked_fr) {
    // The verdict's name says the set it covers and the contract it was held to.
    const std::string set = r.covered_set();
    if (r.visit_all) {
      visits[set + "_exactly_once"] = r.exactly_once;
    } else {
      visits[set + "_front_set_exact"] = r.front_set_exact;
    }
    visits["ray_image_exact"] = r.image_exact;
    visits["verified"] = r.ok();
    if (!r.first_bad.empty()) visits["first_failure"] = r.first_bad;
  }
}

void add_verdict(nlohmann::json& record, const FrameVerdict& v) {
  for (const auto& [key, value] : v.visits.items()) record["visits"][key] = value;
  record["verify"] = {{"ran", true}, {"ok", v.ok}, {"time_s", v.time_s}, {"checks", v.checks}};
  if (!v.message.empty()) record["verify"]["message"] = v.message;
}

void add_no_verdict(nlohmann::json& record, const std::string& why) {
  record["verify"] = {{"ran", false}};
  if (!why.empty()) record["verify"]["why"] = why;
}

}  // namespace drc
