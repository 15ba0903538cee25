// drc hardcases: every registered kernel on every hard case of configs/hard_cases.json (issue 6),
// the invariant table and the DDA's exact-reference figures as markdown (results/hard_cases.md).
// The runner is harness/hard_cases, shared with tests/hard_cases_test.cpp; here floating-point
// exceptions are read from the flags (a failure becomes a table cell), ctest traps them.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "harness/io/image_io.hpp"
#include "harness/verify/hard_cases.hpp"
#include "tools/cli/commands.hpp"

namespace drc::cli {

namespace {

struct HardCasesCommand {
  std::string config = "configs/hard_cases.json";
  std::string out;
  std::vector<std::string> kernels, cases;
  bool quiet = false;
};

void run(const HardCasesCommand& c) {
  register_input(c.config);
  if (!c.out.empty()) check_outputs({c.out});  // before any work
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
  const std::string md = hard_cases_markdown(config, results, command);
  if (c.out.empty()) {
    fmt::print("{}", md);
  } else {
    write_text_atomic(c.out, md);
  }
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

void add_hardcases(CLI::App& app) {
  auto c = std::make_shared<HardCasesCommand>();
  auto* cmd = app.add_subcommand(
      "hardcases",
      "Every kernel on every hard case (configs/hard_cases.json): invariants and the "
      "float DDA against the exact reference, as markdown; exit 1 on any failure");
  cmd->add_option("--config", c->config, "Hard-case config")->capture_default_str();
  cmd->add_option("--out", c->out, "Markdown file (default: stdout)");
  cmd->add_option("--kernel", c->kernels, "Only these kernels (default: every registered one)");
  cmd->add_option("--case", c->cases, "Only these cases (default: all)");
  cmd->add_flag("--quiet", c->quiet, "No progress on stderr");
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
