// drc run: a config's sweep into a results file (drc table, export, compare:
// tools/cli/results.cpp).
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "harness/experiment/record.hpp"
#include "harness/experiment/runner.hpp"
#include "harness/experiment/shard.hpp"
#include "harness/io/load_common.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"

namespace drc::cli {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) {
  g_stop.store(true);
}

struct RunCommand {
  std::string config;
  bool force = false, explain = false, quiet = false;
  std::string command_line;
  std::string
      shard;  // "I/N": only the cases whose sweep index is I mod N (harness/experiment/shard.hpp)
};

void run(const RunCommand& c) {
  // A bad --shard is refused before the config is read or anything is written.
  std::optional<Shard> shard;
  if (!c.shard.empty()) shard = parse_shard(c.shard);
  if (c.config.empty()) {
    if (!c.explain)
      throw std::invalid_argument("drc run needs a CONFIG (--explain alone: the keys)");
    fmt::print("{}", config_defaults());
    return;
  }
  Config cfg = load_config(c.config);
  if (shard) {
    apply_shard(cfg, *shard);
    cfg.output = shard_output_path(cfg.output, *shard);
  }
  // Every file the config names is checked (a regular file, readable: a FIFO never blocks) before
  // any work, folder or output; each becomes an input no output may replace.
  for (std::size_t i = 0; i < cfg.scenes.size(); ++i) {
    const std::string& file = cfg.scenes[i].source.file;
    if (file.empty()) continue;
    try {
      const InputFile probe(file);
    } catch (const LoadError& e) {
      throw ConfigError(fmt::format("/setup/scenes/{}", i), e.what());
    }
  }
  if (c.explain) {
    fmt::print("{}\n", config_defaults());
    fmt::print(
        "{}: experiment '{}', {} scenes, {} cases{} -> {}\n", c.config, cfg.experiment,
        cfg.scenes.size(), cfg.cases.size(),
        shard ? fmt::format(" (shard {}/{} of {})", shard->index, shard->count, shard->cases_total)
              : "",
        cfg.output);
    for (std::size_t i = 0; i < cfg.cases.size() && i < 10; ++i)
      fmt::print("  {}\n", cfg.cases[i].id);
    if (cfg.cases.size() > 10) fmt::print("  ... {} more\n", cfg.cases.size() - 10);
    return;
  }
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);
  RunOptions opt;
  opt.force = c.force;
  opt.quiet = c.quiet;
  opt.command_line = c.command_line;
  opt.stop = &g_stop;
  if (shard) opt.shard = shard_json(*shard);
  const RunSummary s = run_experiment(cfg, opt);
  std::fprintf(stderr,
               "drc run: %zu cases: %zu measured, %zu reused from %s, %zu failed verification, "
               "%zu noisy, %zu measured on a busy machine%s\n",
               s.total, s.ran, s.skipped, cfg.output.c_str(), s.verify_failures, s.noisy, s.busy,
               s.interrupted ? "; interrupted (rerun to resume)" : "");
  if (s.interrupted)
    set_exit_code(130);
  else if (s.verify_failures > 0)
    set_exit_code(1);
}

}  // namespace

void add_run(CLI::App& app, int argc, char** argv) {
  auto c = std::make_shared<RunCommand>();
  for (int i = 0; i < argc; ++i) c->command_line += (i ? " " : "") + std::string(argv[i]);
  auto* cmd = app.add_subcommand(
      "run",
      "Run a config's sweep into a results file (resumes; Ctrl-C stops after the current case)");
  cmd->add_option("config", c->config, "Experiment config (JSON); optional with --explain");
  cmd->add_flag("--force", c->force, "Rerun cases already in the results file");
  cmd->add_flag("--explain", c->explain,
                "Print every config key with its default (the README's key list), and the expanded "
                "cases of CONFIG if given; run nothing");
  cmd->add_flag("--quiet", c->quiet, "No progress on stderr");
  cmd->add_option(
      "--shard", c->shard,
      "I/N: run only the cases whose index in the expanded sweep is I mod N (0 <= I < N), "
      "into OUTPUT.shard-I-of-N.json; combine the N files with drc merge");
  cmd->callback([c] { run(*c); });
}

}  // namespace drc::cli
