// Where and under what noise a number was measured. A results file holds a list of
// contexts (commit, dirty flag, build, compiler, CPU, cores, host, date, Google Benchmark's view
// of the machine) and each case record names the one it was measured in by index, so a file
// never claims a context for records it did not measure: resumed and merged files keep each
// record's own. A stored record is reused only when its fully resolved case and its context
// match the run's (same_context, case_key in runner.cpp).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace drc {

/// The context of this run: machine_context() + git commit, dirty flag and a hash of the diff
/// (the results/ folder excluded: results do not change what is measured), the command line,
/// and Google Benchmark's library build type and CPU-scaling verdict.
nlohmann::json run_context(const std::string& command_line);

/// The context fields that must be equal for a stored record to be reused.
const std::vector<std::string>& reuse_context_fields();
/// The first of reuse_context_fields() where a and b differ ("" if none).
std::string context_difference(const nlohmann::json& a, const nlohmann::json& b);

/// The machine's state around one timed trial: load averages (1, 5, 15 min), the CPU frequency
/// governor and boost where /sys exposes them, Google Benchmark's CPU-scaling verdict.
struct NoiseProbe {
  double load[3] = {0, 0, 0};
  std::string governor;     // empty: not exposed
  int boost = -1;           // 1 on, 0 off, -1 not exposed
  std::string cpu_scaling;  // enabled | disabled | unknown (Google Benchmark's CPUInfo)
  static NoiseProbe now();
  /// Busy: the 1-minute load is above the number of cores.
  bool busy() const;
};

/// The record's `noise` block from the probes before and after the timed trial.
nlohmann::json noise_json(const NoiseProbe& before, const NoiseProbe& after);

/// Index of `ctx` in `contexts` (appended if absent; compared as JSON).
std::size_t context_index(nlohmann::json& contexts, const nlohmann::json& ctx);

/// The contexts of a results file: `contexts` (schema 2), or the single `context` block of
/// schema 1 files (which claimed it for every record).
nlohmann::json contexts_of(const nlohmann::json& doc);
/// The context of one record of `doc` (null if the record names none that exists).
nlohmann::json context_of(const nlohmann::json& doc, const nlohmann::json& record);

}  // namespace drc
