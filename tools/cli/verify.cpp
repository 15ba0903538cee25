// drc verify: the exactly-once sweep over random directions and dims (fr-lines.md §6).
#include <fmt/format.h>

#include <chrono>
#include <cstdio>

#include "harness/verify/verify_sweep.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"

namespace drc::cli {

namespace {

struct VerifyCommand {
  std::size_t directions = 2000;
  std::uint64_t seed = 7;
  std::vector<std::string> kernels;
  int threads = 0;
  std::int64_t grain = 4;
  std::string partitioner = "auto";
  bool quiet = false;
};

void run(const VerifyCommand& c) {
  std::vector<const KernelInfo*> kernels;
  if (c.kernels.empty()) {
    for (const auto& k : kernel_table()) {
      if (k.space == IndexSpace::rays && k.exactly_once) kernels.push_back(&k);
    }
  } else {
    for (const auto& name : c.kernels) {
      const KernelInfo& k = find_kernel(name);
      if (k.space != IndexSpace::rays || !k.exactly_once) {
        throw std::invalid_argument(fmt::format(
            "kernel {} does not guarantee exactly-once visits; verify checks FR kernels only",
            name));
      }
      kernels.push_back(&k);
    }
  }
  ParallelOptions parallel;
  parallel.grain = c.grain;
  parallel.partitioner = parse_partitioner(c.partitioner);
  if (c.grain < 1) throw std::invalid_argument("--grain must be >= 1");
  const ThreadLimit limit(c.threads);
  const auto cases = verify_cases(c.directions, c.seed);
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](std::size_t done, std::size_t total) {
    if (c.quiet || (done % 200 != 0 && done != total)) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "\rverify: case %zu of %zu, %.1f s elapsed, ~%.1f s left", done, total, el,
                 el / static_cast<double>(done) * static_cast<double>(total - done));
    if (done == total) std::fprintf(stderr, "\n");
  };
  const VerifySweepResult r = run_verify_sweep(kernels, cases, parallel, progress);
  for (const auto& m : r.failure_messages) std::fprintf(stderr, "FAIL %s\n", m.c_str());
  std::string names;
  for (const auto* k : kernels) names += (names.empty() ? "" : ",") + k->name;
  fmt::print(
      "verify: {} cases x {} kernels ({}) x 2 modes = {} checks, {} voxels: {} passed, {} failed\n",
      r.cases, kernels.size(), names, r.checks, r.voxels_checked, r.checks - r.failures,
      r.failures);
  if (r.failures > 0) set_exit_code(1);
}

}  // namespace

void add_verify(CLI::App& app) {
  auto c = std::make_shared<VerifyCommand>();
  auto* cmd = app.add_subcommand(
      "verify",
      "Exactly-once sweep: random directions over all 48 sign/axis cases and special "
      "ones, random dims and volumes, visit-all and first-hit modes");
  cmd->add_option("--directions", c->directions, "Random directions (after the special ones)")
      ->capture_default_str()
      ->check(integer_in(0, 10'000'000));
  cmd->add_option("--seed", c->seed, "Seed of the sweep")
      ->capture_default_str()
      ->check(unsigned_in(0, UINT64_MAX));
  cmd->add_option("--kernel", c->kernels, "Kernels to check (default: every exactly-once kernel)");
  cmd->add_option("--threads", c->threads, "Cap oneTBB's threads")
      ->check(integer_in(0, kMaxThreads));
  cmd->add_option("--grain", c->grain, "Grain of the 2D blocked range")
      ->capture_default_str()
      ->check(integer_in(1, kMaxGrain));
  cmd->add_option("--partitioner", c->partitioner, "auto, simple or static")->capture_default_str();
  cmd->add_flag("--quiet", c->quiet, "No progress on stderr");
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
