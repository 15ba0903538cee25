// Resume only what is the same: a record of a previous results file is reused only
// when its fully resolved case (every axis, timing, verify, effects, accuracy) and its context
// (commit and dirty flag, build, CPU, host: reuse_context_fields) equal this run's; every other
// case is measured again, and the plan says why.
#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/experiment/config.hpp"

namespace drc {

/// The case as it will be measured, every resolved value written out: the record's `case` block
/// and the key of resume.
nlohmann::json resolved_case(const Config& config, const Case& c);

struct ResumePlan {
  /// Per case of the config (same order): the stored record to reuse, or null to measure.
  std::vector<nlohmann::json> reuse;
  /// Per reused record, its own context (from the previous file).
  std::vector<nlohmann::json> reuse_context;
  /// Why cases are measured: reason -> count ("new", "forced", "other git_commit", ...).
  std::map<std::string, std::size_t> reasons;
  std::size_t reused = 0, to_measure = 0;
  std::string previous_note;  // why a previous file was not read at all (empty: read or absent)
  /// One line: "N reused, M to measure (a new, b measured with other git_commit, ...)".
  std::string summary() const;
};

/// Plans a run against the previous results file (parsed; null when there is none).
ResumePlan plan_resume(const Config& config, const nlohmann::json& previous,
                       const nlohmann::json& context, bool force);

}  // namespace drc
