// drc hardcases: every registered kernel on every hard case of configs/hard_cases.json.
// The results go to JSON first (results/hard_cases.json: the run's context — commit, dirty flag,
// build, machine, date — and every invariant's counts and first failure, the DDA's
// exact-reference figures), and the markdown (results/hard_cases.md) is derived from that JSON,
// so both say the same and the markdown can be regenerated without running (--from).
// The runner is harness/verify/hard_cases, shared with tests/hard_cases_test.cpp; here
// floating-point exceptions are read from the flags (a failure becomes a table cell), ctest traps
// them.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>

#include "harness/experiment/provenance.hpp"
#include "harness/io/image_io.hpp"
#include "harness/verify/hard_cases.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

namespace {

using nlohmann::json;

constexpr int kHardCasesFormat = 1;

struct HardCasesCommand {
  std::string config = "configs/hard_cases.json";
  std::string out, markdown, from;
  std::vector<std::string> kernels, cases;
  bool quiet = false;
  std::string command_line;
};

json mismatch_json(const TraversalMismatch& m) {
  return {{"rays", m.rays},
          {"rays_differing", m.rays_differing},
          {"rays_wrong", m.rays_wrong},
          {"reference", m.reference},
          {"visited", m.visited},
          {"missed", m.missed},
          {"extra", m.extra},
          {"missed_interior", m.missed_interior},
          {"extra_untouched", m.extra_untouched},
          {"repeats", m.repeats}};
}

TraversalMismatch mismatch_from(const json& j) {
  TraversalMismatch m;
  m.rays = j.at("rays");
  m.rays_differing = j.at("rays_differing");
  m.rays_wrong = j.at("rays_wrong");
  m.reference = j.at("reference");
  m.visited = j.at("visited");
  m.missed = j.at("missed");
  m.extra = j.at("extra");
  m.missed_interior = j.at("missed_interior");
  m.extra_untouched = j.at("extra_untouched");
  m.repeats = j.at("repeats");
  return m;
}

constexpr const char* kRaySets[] = {"near", "far", "explicit", "explicit_far"};

std::optional<TraversalFigures>* ray_set(KernelCaseResult& r, int i) {
  std::optional<TraversalFigures>* sets[] = {&r.near, &r.far, &r.explicit_rays, &r.explicit_far};
  return sets[i];
}

json result_json(KernelCaseResult r) {
  json inv = json::object();
  for (int i = 0; i < kInvariantCount; ++i) {
    const InvariantResult& x = r.invariants[static_cast<std::size_t>(i)];
    inv[invariant_name(static_cast<Invariant>(i))] = {{"applicable", x.applicable},
                                                      {"checked", x.checked},
                                                      {"failed", x.failed},
                                                      {"first_failure", x.first_failure}};
  }
  json j = {{"case", r.case_name},   {"kernel", r.kernel}, {"views", r.views},
            {"ok", r.ok()},          {"invariants", inv},  {"traversal", r.traversal},
            {"rays", json::object()}};
  for (int s = 0; s < 4; ++s) {
    const auto& f = *ray_set(r, s);
    if (f)
      j["rays"][kRaySets[s]] = {{"own", mismatch_json(f->own)},
                                {"intended", mismatch_json(f->intended)}};
  }
  return j;
}

KernelCaseResult result_from(const json& j) {
  KernelCaseResult r;
  r.case_name = j.at("case");
  r.kernel = j.at("kernel");
  r.views = j.at("views");
  r.traversal = j.at("traversal");
  for (int i = 0; i < kInvariantCount; ++i) {
    const json& x = j.at("invariants").at(invariant_name(static_cast<Invariant>(i)));
    InvariantResult& out = r.invariants[static_cast<std::size_t>(i)];
    out.applicable = x.at("applicable");
    out.checked = x.at("checked");
    out.failed = x.at("failed");
    out.first_failure = x.at("first_failure");
  }
  for (int s = 0; s < 4; ++s) {
    if (j.at("rays").contains(kRaySets[s])) {
      const json& f = j["rays"][kRaySets[s]];
      *ray_set(r, s) =
          TraversalFigures{mismatch_from(f.at("own")), mismatch_from(f.at("intended"))};
    }
  }
  return r;
}

// The markdown of a hard-cases JSON document: where and when it was measured, then the tables.
std::string markdown_of(const json& doc, const std::string& source) {
  const HardCaseConfig config = load_hard_cases(doc.at("config_file").get<std::string>());
  std::vector<KernelCaseResult> results;
  for (const json& r : doc.at("results")) results.push_back(result_from(r));
  const json& ctx = doc.at("context");
  std::string md = hard_cases_markdown(config, results, doc.at("command").get<std::string>());
  const std::string where = fmt::format(
      "Measured at commit `{}`{} ({} build), on {} ({} cores, host {}), {}; derived from `{}` "
      "(`drc hardcases --from {} --markdown FILE` rewrites this file from it).\n\n",
      ctx.value("git_commit", "unknown").substr(0, 12),
      ctx.value("git_dirty", false) ? " (dirty)" : "", ctx.value("build_type", "?"),
      ctx.value("cpu", "?"), ctx.value("cores", 0), ctx.value("host", "?"), ctx.value("date", "?"),
      source, source);
  const auto heading_end = md.find("\n\n");
  return md.substr(0, heading_end + 2) + where + md.substr(heading_end + 2);
}

json read_hard_cases_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("cannot open hard-cases results '{}'", path));
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("'{}' is not valid JSON: {}", path, e.what()));
  }
  if (!doc.is_object() || doc.value("kind", std::string()) != "drc hardcases" ||
      doc.value("format_version", 0) != kHardCasesFormat || !doc.contains("results") ||
      !doc.contains("context")) {
    throw std::runtime_error(fmt::format(
        "'{}' is not a drc hardcases results file of format {} (drc hardcases --out writes them)",
        path, kHardCasesFormat));
  }
  return doc;
}

void run(const HardCasesCommand& c) {
  if (!c.from.empty()) {
    if (c.markdown.empty()) throw std::invalid_argument("--from needs --markdown FILE");
    register_input(c.from);
    check_outputs({c.markdown});
    const json doc = read_hard_cases_json(c.from);
    std::string md;
    try {
      md = markdown_of(doc, c.from);
    } catch (const json::exception& e) {
      throw std::runtime_error(fmt::format("'{}': {}", c.from, e.what()));
    }
    write_text_atomic(c.markdown, md);
    return;
  }
  register_input(c.config);
  std::vector<std::string> outputs;
  if (!c.out.empty()) outputs.push_back(c.out);
  if (!c.markdown.empty()) outputs.push_back(c.markdown);
  if (!outputs.empty()) check_outputs(outputs);  // before any work
  const HardCaseConfig config = load_hard_cases(c.config);
  std::vector<const KernelInfo*> kernels;
  if (c.kernels.empty()) {
    for (const KernelInfo& k : kernel_table()) kernels.push_back(&k);
  } else {
    for (const std::string& name : c.kernels) kernels.push_back(&find_kernel(name));
  }
  std::vector<const HardCase*> cases;
  for (const HardCase& hc : config.cases) {
    if (c.cases.empty() || std::find(c.cases.begin(), c.cases.end(), hc.name) != c.cases.end()) {
      cases.push_back(&hc);
    }
  }
  for (const std::string& name : c.cases) {
    if (std::none_of(config.cases.begin(), config.cases.end(),
                     [&](const HardCase& hc) { return hc.name == name; })) {
      throw std::invalid_argument("unknown case '" + name + "' in " + c.config);
    }
  }
  std::vector<KernelCaseResult> results;
  bool ok = true;
  const auto t0 = std::chrono::steady_clock::now();
  for (const HardCase* hc : cases) {
    for (const KernelInfo* k : kernels) {
      results.push_back(run_hard_case(config, *hc, *k, FpMode::flags));
      ok = ok && results.back().ok();
      if (!c.quiet) {
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "hardcases: %-28s %-10s %s (%.1f s)\n", hc->name.c_str(),
                     k->name.c_str(), results.back().ok() ? "ok" : "FAIL", s);
      }
    }
  }
  std::string command = "drc hardcases --config " + c.config;
  for (const auto& k : c.kernels) command += " --kernel " + k;
  for (const auto& n : c.cases) command += " --case " + n;
  if (!c.out.empty()) command += " --out " + c.out;
  if (!c.markdown.empty()) command += " --markdown " + c.markdown;
  json doc = {{"kind", "drc hardcases"},
              {"format_version", kHardCasesFormat},
              {"context", run_context(c.command_line)},
              {"command", command},
              {"config_file", c.config},
              {"ok", ok},
              {"results", json::array()}};
  for (const auto& r : results) doc["results"].push_back(result_json(r));
  const std::string source = c.out.empty() ? "(this run)" : c.out;
  const std::string md = markdown_of(doc, source);
  if (!c.out.empty()) write_text_atomic(c.out, doc.dump(1) + "\n");
  if (!c.markdown.empty()) write_text_atomic(c.markdown, md);
  if (c.out.empty() && c.markdown.empty()) fmt::print("{}", md);
  for (const auto& r : results) {
    for (int i = 0; i < kInvariantCount; ++i) {
      const auto& inv = r.invariants[static_cast<std::size_t>(i)];
      if (inv.failed) {
        std::fprintf(stderr, "FAIL %s %s %s: %s\n", r.case_name.c_str(), r.kernel.c_str(),
                     invariant_name(static_cast<Invariant>(i)), inv.first_failure.c_str());
      }
    }
  }
  if (!ok) set_exit_code(1);
}

}  // namespace

void add_hardcases(CLI::App& app, int argc, char** argv) {
  auto c = std::make_shared<HardCasesCommand>();
  for (int i = 0; i < argc; ++i) c->command_line += (i ? " " : "") + std::string(argv[i]);
  auto* cmd = app.add_subcommand(
      "hardcases",
      "Every kernel on every hard case (configs/hard_cases.json): invariants and the float DDA "
      "against the exact reference, as JSON with the run's context and markdown derived from "
      "it; exit 1 on any failure");
  cmd->add_option("--config", c->config, "Hard-case config")->capture_default_str();
  cmd->add_option("--out", c->out,
                  "JSON results (context, every invariant, the DDA figures), e.g. "
                  "results/hard_cases.json");
  cmd->add_option("--markdown", c->markdown,
                  "Markdown derived from the JSON, e.g. results/hard_cases.md (without --out or "
                  "--markdown: markdown on stdout)");
  cmd->add_option("--from", c->from,
                  "Run nothing: derive --markdown from this JSON written by an earlier --out");
  cmd->add_option("--kernel", c->kernels, "Only these kernels (default: every registered one)");
  cmd->add_option("--case", c->cases, "Only these cases (default: all)");
  cmd->add_flag("--quiet", c->quiet, "No progress on stderr");
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
