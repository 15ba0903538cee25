// `drc run`: every case of a config, timed through Google Benchmark (registered at run time,
// wall-clock time since the kernels run on oneTBB), verified after its timed trial and apart from
// it, recorded in one results file. The file is rewritten through a temporary file and a rename
// after every case, so an interrupted run leaves a valid file, and a rerun skips the cases it
// already holds (unless forced).
#pragma once
#include <atomic>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "harness/experiment/config.hpp"

namespace drc {

// 2: per-record provenance (contexts + record.context), resolved case, noise, median interval.
// 3: one meaning per counter: visits.tested / proven_empty / decided (+ samples, voxel_reads),
//    verdicts named by the set they cover (tested_|decided_exactly_once, ..._front_set_exact),
//    cast_s.
inline constexpr int kResultsSchemaVersion = 3;

struct RunOptions {
  bool force = false;                       // rerun cases already in the results file
  bool quiet = false;                       // no progress on stderr
  std::string command_line;                 // recorded in the context block
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT) to stop after the current case
  nlohmann::json
      shard;  // context.shard of `drc run --shard` (harness/experiment/shard.hpp); null: unsharded
};

struct RunSummary {
  std::size_t total = 0, ran = 0, skipped = 0, verify_failures = 0;
  std::size_t noisy = 0, busy = 0;  // measured cases that never settled / ran on a busy machine
  std::string reuse_summary;        // ResumePlan::summary(): reused, measured and why
  bool interrupted = false;
};

/// Checks that the output can be written (creating its folder) before any work starts; throws
/// ConfigError("/output", ...) otherwise.
void check_output_writable(const std::string& path);

/// Box filter of an s x s supersampled screen: a pixel hits where at least half its rays do;
/// depth, normal and value average over the rays that hit, shade over all of them.
ScreenImage box_downsample(const ScreenImage& fine, int s);

RunSummary run_experiment(const Config& config, const RunOptions& options);

}  // namespace drc
