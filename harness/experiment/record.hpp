// JSON records of frames, shared by `drc render --json` and the results files of `drc run`.
#pragma once
#include <nlohmann/json.hpp>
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
/// Adds `histogram`, `exactly_once` / `front_set_exact` and the verdict to a visits block.
void add_verification(nlohmann::json& visits, const VisitReport& report, bool early_termination);

/// The machine and build: compiler, flags, build type, CPU, cores, oneTBB version, host, date.
nlohmann::json machine_context();

}  // namespace drc
