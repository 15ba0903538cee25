// The one verifier entry point: what `drc run`, `drc render --verify`, `drc verify` and MPI
// rendering check after a timed frame, chosen by the kernel's metadata (its index space, its
// projection), never by its name.
//
// Ray-space kernels: the frame is cast again through the verify path (visits counted per voxel,
// untimed); first_hit is checked against the independent full-scan reference (verify_fr: ray image
// bit for bit, exactly-once or the exact front set), the other projections against the same rays in
// another order (verify_projection). Per-pixel kernels: the visit histogram is measured, and every
// pixel of the timed screen is replayed through the kernel's trace hook (verify_pixels: t strictly
// increasing, sound steps, the step bound, no NaN/Inf). Both: the verify pass's counters must equal
// the timed pass's.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "harness/core/frame.hpp"
#include "harness/core/kernel.hpp"
#include "harness/render/render.hpp"
#include "harness/verify/verify.hpp"

namespace drc {

struct FrameVerdict {
  bool ok = true;
  std::string checks;   // what was checked, in words
  std::string message;  // the first failure, replayable (kernel, direction, dims, ray); or empty
  nlohmann::json visits = nlohmann::json::object();  // entries for the record's `visits` block
  double time_s = 0;
};

/// Verifies the frame `timed` (the last timed frame of kernel on `in`; nullptr: no timed frame to
/// compare with, as in the exactly-once sweep). Untimed, serial where the checks are.
FrameVerdict verify_frame(const KernelInfo& kernel, const KernelInput& in,
                          const ParallelOptions& parallel, const Frame* timed);

/// Adds to a visits block the per-voxel histogram (`histogram_of`: voxel tests, or field samples
/// for kernels that test no voxel, judged by the pass's counters), the proven-empty checks and the
/// verdict named by the set it covers and its contract (`tested_exactly_once`,
/// `decided_front_set_exact`, ...).
void add_verification(nlohmann::json& visits, const VisitReport& report, const Counters& counters);

/// The verdict into a frame record: its visits entries into record["visits"] and
/// record["verify"] = {ran, ok, time_s, checks[, message]}. The same shape in every record.
void add_verdict(nlohmann::json& record, const FrameVerdict& verdict);
/// record["verify"] = {"ran": false} (and why): the verifier did not run for this frame.
void add_no_verdict(nlohmann::json& record, const std::string& why = {});

}  // namespace drc
