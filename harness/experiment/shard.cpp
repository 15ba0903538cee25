#include "harness/experiment/shard.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "harness/experiment/provenance.hpp"
#include "harness/experiment/runner.hpp"
#include "harness/io/image_io.hpp"
#include "harness/io/json_reader.hpp"

namespace drc {

namespace {

using nlohmann::json;

// A non-negative decimal integer and nothing else ("07" is fine, "+1", " 1", "1e2" are not).
bool parse_count(const std::string& s, std::int64_t& out) {
  if (s.empty() || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// The build fields every shard must share: results from different code or builds do not merge.
// Machines may differ: each record keeps its own context (harness/experiment/provenance.hpp).
constexpr const char* kSameBuild[] = {"git_commit", "git_dirty",  "compiler",
                                      "flags",      "build_type", "tbb_version"};

}  // namespace

Shard parse_shard(const std::string& spec) {
  const auto slash = spec.find('/');
  Shard s;
  if (slash == std::string::npos || !parse_count(spec.substr(0, slash), s.index) ||
      !parse_count(spec.substr(slash + 1), s.count)) {
    throw std::invalid_argument(fmt::format(
        "--shard '{}': expected I/N, two non-negative integers with I < N (e.g. 0/4)", spec));
  }
  if (s.count < 1)
    throw std::invalid_argument(fmt::format("--shard '{}': the shard count N must be >= 1", spec));
  if (s.index >= s.count) {
    throw std::invalid_argument(
        fmt::format("--shard '{}': the shard index must be below the count (0 <= I < {}), got {}",
                    spec, s.count, s.index));
  }
  return s;
}

std::string shard_output_path(const std::string& output, const Shard& shard) {
  std::filesystem::path p(output);
  const std::string ext = p.extension().string();
  const std::string stem = p.stem().string();
  p.replace_filename(fmt::format("{}.shard-{}-of-{}{}", stem, shard.index, shard.count,
                                 ext.empty() ? ".json" : ext));
  return p.string();
}

void apply_shard(Config& config, Shard& shard) {
  shard.cases_total = config.cases.size();
  std::vector<Case> kept;
  for (std::size_t i = 0; i < config.cases.size(); ++i) {
    if (static_cast<std::int64_t>(i % static_cast<std::size_t>(shard.count)) == shard.index) {
      kept.push_back(config.cases[i]);
    }
  }
  config.cases = std::move(kept);
}

json shard_json(const Shard& shard) {
  return {{"index", shard.index},
          {"count", shard.count},
          {"cases_total", shard.cases_total},
          {"rule", "case index in the expanded sweep mod count == index"}};
}

json merge_results(const std::vector<json>& shards, const std::vector<std::string>& names,
                   const std::string& command_line) {
  if (shards.empty()) throw std::invalid_argument("merge: no shard files given");
  auto fail = [](const std::string& what) { throw std::invalid_argument("merge: " + what); };
  for (std::size_t f = 0; f < shards.size(); ++f) {
    const json& d = shards[f];
    if (!d.is_object() || d.value("schema_version", -1) != kResultsSchemaVersion) {
      fail(fmt::format(
          "{}: schema_version {} (this drc reads {})", names[f],
          d.is_object() && d.contains("schema_version") ? d["schema_version"].dump() : "missing",
          kResultsSchemaVersion));
    }
    for (const char* key : {"experiment", "contexts", "config", "cases"}) {
      if (!d.contains(key)) fail(fmt::format("{}: not a results file (no '{}')", names[f], key));
    }
    if (!d["cases"].is_array()) fail(fmt::format("{}: 'cases' is not an array", names[f]));
    if (!d["contexts"].is_array()) fail(fmt::format("{}: 'contexts' is not an array", names[f]));
    const json& sh = d.value("shard", json());
    if (!sh.is_object() || !sh.contains("index") || !sh.contains("count") ||
        !sh["index"].is_number_integer() || !sh["count"].is_number_integer()) {
      fail(fmt::format("{}: not a shard file (no shard block; made by drc run without --shard)",
                       names[f]));
    }
  }
  const json& first = shards[0];
  const std::int64_t count = first["shard"]["count"].get<std::int64_t>();
  // The build every context of every shard must share: the first context found.
  json build;
  std::string build_file;
  for (std::size_t f = 0; f < shards.size() && build.is_null(); ++f) {
    if (!shards[f]["contexts"].empty()) {
      build = shards[f]["contexts"][0];
      build_file = names[f];
    }
  }
  std::map<std::int64_t, std::size_t> file_of_shard;
  for (std::size_t f = 0; f < shards.size(); ++f) {
    const json& d = shards[f];
    if (d["experiment"] != first["experiment"]) {
      fail(fmt::format("{} is experiment {} but {} is {}", names[f], d["experiment"].dump(),
                       names[0], first["experiment"].dump()));
    }
    if (d["config"] != first["config"]) {
      fail(fmt::format("{} and {} were made from different configs", names[f], names[0]));
    }
    for (const json& ctx : d["contexts"]) {
      for (const char* key : kSameBuild) {
        const json a = ctx.is_object() ? ctx.value(key, json()) : json();
        const json b = build.value(key, json());
        if (a != b) {
          fail(fmt::format(
              "{} and {} differ in context.{} ({} vs {}): results of different builds do not merge",
              names[f], build_file, key, a.dump(), b.dump()));
        }
      }
    }
    const json& sh = d["shard"];
    const std::int64_t n = sh["count"].get<std::int64_t>(), i = sh["index"].get<std::int64_t>();
    if (n != count)
      fail(fmt::format("{} is shard {}/{} but {} is one of {} shards", names[f], i, n, names[0],
                       count));
    if (i < 0 || i >= n) fail(fmt::format("{}: bad shard {}/{}", names[f], i, n));
    if (auto it = file_of_shard.find(i); it != file_of_shard.end()) {
      fail(fmt::format("shard {}/{} given twice: {} and {}", i, n, names[it->second], names[f]));
    }
    file_of_shard[i] = f;
  }
  for (std::int64_t i = 0; i < count; ++i) {
    if (!file_of_shard.count(i)) {
      fail(fmt::format("shard {}/{} is missing (got {} of {} shard files)", i, count, shards.size(),
                       count));
    }
  }

  // The sweep as the config expands it: the expected case ids, in order, each in one shard.
  Config cfg;
  try {
    cfg = parse_config(first["config"]);
  } catch (const std::exception& e) {
    fail(fmt::format("{}: its config no longer parses: {}", names[0], e.what()));
  }
  std::map<std::string, std::size_t> case_index;
  for (std::size_t i = 0; i < cfg.cases.size(); ++i) case_index[cfg.cases[i].id] = i;
  std::vector<const json*> merged(cfg.cases.size(), nullptr);
  std::vector<std::size_t> from(cfg.cases.size(), 0);
  for (std::size_t f = 0; f < shards.size(); ++f) {
    const std::int64_t i = shards[f]["shard"]["index"].get<std::int64_t>();
    for (const json& rec : shards[f]["cases"]) {
      const std::string id = rec.is_object() ? rec.value("id", std::string()) : std::string();
      const auto it = case_index.find(id);
      if (it == case_index.end())
        fail(fmt::format("{}: case '{}' is not in the config's sweep", names[f], id));
      const std::size_t k = it->second;
      if (merged[k] != nullptr) {
        fail(fmt::format("case '{}' is in both {} and {} (overlapping shards)", id, names[from[k]],
                         names[f]));
      }
      if (static_cast<std::int64_t>(k % static_cast<std::size_t>(count)) != i) {
        fail(fmt::format("{}: case '{}' (sweep index {}) belongs to shard {}/{}, not {}/{}",
                         names[f], id, k, k % static_cast<std::size_t>(count), count, i, count));
      }
      merged[k] = &rec;
      from[k] = f;
    }
  }
  std::size_t missing = 0;
  std::size_t first_missing = 0;
  for (std::size_t k = 0; k < merged.size(); ++k) {
    if (merged[k] == nullptr && missing++ == 0) first_missing = k;
  }
  if (missing > 0) {
    const std::size_t shard = first_missing % static_cast<std::size_t>(count);
    fail(
        fmt::format("{} of {} cases are missing, first '{}' of shard {}/{} ({}): finish it with "
                    "drc run --shard {}/{}",
                    missing, merged.size(), cfg.cases[first_missing].id, shard, count,
                    names[file_of_shard[static_cast<std::int64_t>(shard)]], shard, count));
  }

  // Each record keeps its own context: the shards' contexts are pooled and the records' indices
  // renumbered into the pool.
  json contexts = json::array();
  std::vector<std::vector<std::size_t>> renumber(shards.size());
  for (std::size_t f = 0; f < shards.size(); ++f)
    for (const json& ctx : shards[f]["contexts"])
      renumber[f].push_back(context_index(contexts, ctx));
  json sources = json::array();
  for (std::int64_t i = 0; i < count; ++i) {
    const std::size_t f = file_of_shard[i];
    sources.push_back({{"file", names[f]},
                       {"shard", shards[f]["shard"]},
                       {"cases", shards[f]["cases"].size()},
                       {"contexts", renumber[f]}});
  }
  json cases = json::array();
  for (std::size_t k = 0; k < merged.size(); ++k) {
    json rec = *merged[k];
    const std::size_t f = from[k];
    if (rec.contains("context") && rec["context"].is_number_unsigned()) {
      const std::size_t c = rec["context"].get<std::size_t>();
      if (c >= renumber[f].size())
        fail(fmt::format("{}: case '{}' names context {} of {}", names[f],
                         rec.value("id", std::string()), c, renumber[f].size()));
      rec["context"] = renumber[f][c];
    } else {
      fail(fmt::format("{}: case '{}' names no context", names[f], rec.value("id", std::string())));
    }
    cases.push_back(std::move(rec));
  }
  return {{"schema_version", kResultsSchemaVersion},
          {"experiment", first["experiment"]},
          {"config", first["config"]},
          {"contexts", contexts},
          {"merged_from", sources},
          {"merge_command_line", command_line},
          {"cases", cases}};
}

std::size_t merge_result_files(const std::string& output, const std::vector<std::string>& inputs,
                               const std::string& command_line) {
  std::vector<json> docs;
  for (const std::string& path : inputs) {
    try {
      docs.push_back(read_json_file(path));  // strict: a regular file, no duplicate keys
    } catch (const ConfigError& e) {
      throw std::runtime_error(fmt::format("merge: '{}' is not valid JSON: {}", path, e.what()));
    }
  }
  for (const std::string& path : inputs) {
    std::error_code ec;
    if (std::filesystem::equivalent(path, output, ec)) {
      throw std::invalid_argument(fmt::format("merge: the output '{}' is also an input", output));
    }
  }
  const json merged = merge_results(docs, inputs, command_line);
  write_text_atomic(output, merged.dump(1) + "\n");
  return merged["cases"].size();
}

}  // namespace drc
