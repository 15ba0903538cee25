#include "harness/experiment/provenance.hpp"

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <stdlib.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "harness/experiment/record.hpp"

namespace drc {

namespace {

using nlohmann::json;

std::string run_command(const std::string& cmd) {
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe.get())) > 0) out.append(buf, n);
  return out;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string fnv1a_hex(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

std::string read_first_line(const char* path) {
  std::ifstream in(path);
  std::string line;
  if (in) std::getline(in, line);
  return line;
}

// Google Benchmark's own context as its JSON reporter writes it (library build type, CPU
// scaling, caches), so the results carry what the timer knew about the machine.
json benchmark_context() {
  std::ostringstream out, err;
  benchmark::JSONReporter reporter;
  reporter.SetOutputStream(&out);
  reporter.SetErrorStream(&err);
  reporter.ReportContext(benchmark::BenchmarkReporter::Context());
  reporter.Finalize();
  json j;
  try {
    j = json::parse(out.str());
  } catch (const json::exception&) {
    return json::object();
  }
  const json& c = j.value("context", json::object());
  json b = json::object();
  for (const char* key : {"library_build_type", "cpu_scaling_enabled", "mhz_per_cpu", "num_cpus"})
    if (c.contains(key)) b[key] = c[key];
  return b;
}

const char* scaling_name() {
  switch (benchmark::CPUInfo::Get().scaling) {
    case benchmark::CPUInfo::ENABLED:
      return "enabled";
    case benchmark::CPUInfo::DISABLED:
      return "disabled";
    default:
      return "unknown";
  }
}

}  // namespace

json run_context(const std::string& command_line) {
  json ctx = machine_context();
  const std::string src = DRC_SOURCE_DIR;
  const std::string git = "git -C '" + src + "' ";
  const std::string commit = trimmed(run_command(git + "rev-parse HEAD 2>/dev/null"));
  ctx["git_commit"] = commit.empty() ? "unknown" : commit;
  // The dirty flag ignores results/: rewriting a results file does not change what is measured
  // (and a run rewrites its own file after every case).
  const std::string paths = " -- . ':(exclude)results' 2>/dev/null";
  const std::string status =
      trimmed(run_command(git + "status --porcelain --untracked-files=no" + paths));
  ctx["git_dirty"] = !status.empty();
  if (!status.empty()) ctx["git_diff_hash"] = fnv1a_hex(run_command(git + "diff HEAD" + paths));
  ctx["command_line"] = command_line;
  ctx["timing"] = "Google Benchmark, UseRealTime, one sample per repetition";
  ctx["benchmark"] = benchmark_context();
  return ctx;
}

const std::vector<std::string>& reuse_context_fields() {
  static const std::vector<std::string> fields = {
      "git_commit", "git_dirty",   "git_diff_hash", "build_type", "flags",
      "compiler",   "tbb_version", "cpu",           "cores",      "host"};
  return fields;
}

std::string context_difference(const json& a, const json& b) {
  for (const std::string& key : reuse_context_fields()) {
    const json x = a.is_object() ? a.value(key, json()) : json();
    const json y = b.is_object() ? b.value(key, json()) : json();
    if (x != y) return key;
  }
  return "";
}

NoiseProbe NoiseProbe::now() {
  NoiseProbe p;
  double l[3] = {0, 0, 0};
  if (getloadavg(l, 3) == 3) {
    for (int i = 0; i < 3; ++i) p.load[i] = l[i];
  }
  p.governor = read_first_line("/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor");
  const std::string boost = read_first_line("/sys/devices/system/cpu/cpufreq/boost");
  const std::string no_turbo = read_first_line("/sys/devices/system/cpu/intel_pstate/no_turbo");
  if (!boost.empty()) {
    p.boost = boost == "1" ? 1 : 0;
  } else if (!no_turbo.empty()) {
    p.boost = no_turbo == "0" ? 1 : 0;
  }
  p.cpu_scaling = scaling_name();
  return p;
}

bool NoiseProbe::busy() const {
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  return load[0] > static_cast<double>(cores);
}

json noise_json(const NoiseProbe& before, const NoiseProbe& after) {
  json n = {{"load_before", {before.load[0], before.load[1], before.load[2]}},
            {"load_after", {after.load[0], after.load[1], after.load[2]}},
            {"busy", before.busy() || after.busy()},
            {"cpu_scaling", before.cpu_scaling}};
  n["governor"] = before.governor.empty() ? json() : json(before.governor);
  n["boost"] = before.boost < 0 ? json() : json(before.boost == 1);
  return n;
}

std::size_t context_index(json& contexts, const json& ctx) {
  for (std::size_t i = 0; i < contexts.size(); ++i)
    if (contexts[i] == ctx) return i;
  contexts.push_back(ctx);
  return contexts.size() - 1;
}

json contexts_of(const json& doc) {
  if (!doc.is_object()) return json::array();
  if (doc.contains("contexts") && doc["contexts"].is_array()) return doc["contexts"];
  if (doc.contains("context") && doc["context"].is_object()) return json::array({doc["context"]});
  return json::array();
}

json context_of(const json& doc, const json& record) {
  const json contexts = contexts_of(doc);
  if (doc.is_object() && !doc.contains("contexts"))
    return contexts.empty() ? json() : contexts[0];  // schema 1: one block for every record
  if (!record.is_object() || !record.contains("context") || !record["context"].is_number_unsigned())
    return json();
  const std::size_t i = record["context"].get<std::size_t>();
  return i < contexts.size() ? contexts[i] : json();
}

}  // namespace drc
