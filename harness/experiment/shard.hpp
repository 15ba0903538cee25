// Sharded sweeps: `drc run CONFIG --shard i/n` runs the cases whose index in the
// expanded sweep is i mod n, into its own results file, so that a Slurm job array or GNU parallel
// can spread one config over machines; `drc merge` checks the shard files against each other and
// against their config and writes the one results file an unsharded run would have written (up
// to timings and the machine fields of the context).
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "harness/experiment/config.hpp"

namespace drc {

struct Shard {
  std::int64_t index = 0;  // 0 <= index < count
  std::int64_t count = 1;
  std::size_t cases_total = 0;  // cases of the whole sweep (filled by apply_shard)
};

/// Parses "I/N" (decimal, 0 <= I < N). Throws std::invalid_argument with one line otherwise.
Shard parse_shard(const std::string& spec);

/// `results/x.json` -> `results/x.shard-I-of-N.json` (the default output of a shard).
std::string shard_output_path(const std::string& output, const Shard& shard);

/// Keeps the cases of the shard (index mod count == shard.index, in sweep order) and records the
/// sweep's size in shard.cases_total.
void apply_shard(Config& config, Shard& shard);

/// The context block's `shard` entry.
nlohmann::json shard_json(const Shard& shard);

/// Merges shard results files (parsed JSON, with the file names for messages) into one results
/// document. Refuses, with one line naming the files: a wrong schema version, a file that is not
/// a shard, different experiments, configs, shard counts, git commits, dirty flags, compilers,
/// flags, build types or oneTBB versions, a shard given twice or missing, a case in two files,
/// a case the config does not make or that belongs to another shard, and a case of the sweep no
/// file holds. Cases come out in sweep order, each record with its own context (the shards'
/// contexts pooled under `contexts`), the shard files under `merged_from`.
nlohmann::json merge_results(const std::vector<nlohmann::json>& shards,
                             const std::vector<std::string>& names,
                             const std::string& command_line);

/// Reads, merges and writes atomically (through a temporary file and a rename). Nothing is
/// written on any refusal. Returns the number of cases written.
std::size_t merge_result_files(const std::string& output, const std::vector<std::string>& inputs,
                               const std::string& command_line);

}  // namespace drc
