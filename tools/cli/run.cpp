// drc run: a config's sweep into a results file; drc table: a results file into a markdown table.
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
  Config cfg = load_config(c.config);
  if (shard) {
    apply_shard(cfg, *shard);
    cfg.output = shard_output_path(cfg.output, *shard);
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
               "drc run: %zu cases: %zu ran, %zu already in %s, %zu failed verification%s\n",
               s.total, s.ran, s.skipped, cfg.output.c_str(), s.verify_failures,
               s.interrupted ? "; interrupted (rerun to resume)" : "");
  if (s.interrupted)
    set_exit_code(130);
  else if (s.verify_failures > 0)
    set_exit_code(1);
}

// Value of a dotted path ("time.median_s") in a record, or null.
const nlohmann::json* lookup(const nlohmann::json& rec, const std::string& path) {
  const nlohmann::json* cur = &rec;
  std::size_t pos = 0;
  while (pos <= path.size()) {
    const std::size_t end = std::min(path.find('.', pos), path.size());
    const std::string key = path.substr(pos, end - pos);
    if (!cur->is_object() || !cur->contains(key)) return nullptr;
    cur = &(*cur)[key];
    pos = end + 1;
  }
  return cur;
}

std::string cell_key(const nlohmann::json& rec, const std::string& field) {
  if (field == "dims") {
    const auto& d = rec["dims"];
    return d[0] == d[1] && d[1] == d[2]
               ? fmt::format("{}^3", d[0].get<long>())
               : fmt::format("{}x{}x{}", d[0].get<long>(), d[1].get<long>(), d[2].get<long>());
  }
  if (field == "view") return rec["view"]["label"].get<std::string>();
  const nlohmann::json* v = lookup(rec, field);
  if (v == nullptr) throw std::invalid_argument(fmt::format("records have no field '{}'", field));
  return v->is_string() ? v->get<std::string>() : v->dump();
}

struct TableCommand {
  std::string results, rows = "kernel", cols = "dims", value = "time.median_s", agg = "median";
  std::string filter;
  double scale = 1.0;
  int digits = 4;
};

void table(const TableCommand& c) {
  std::ifstream in(c.results);
  if (!in) throw std::runtime_error(fmt::format("cannot open results file '{}'", c.results));
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("'{}' is not valid JSON: {}", c.results, e.what()));
  }
  if (!doc.contains("cases")) throw std::runtime_error(fmt::format("'{}' has no cases", c.results));
  if (c.agg != "median" && c.agg != "mean" && c.agg != "min" && c.agg != "max" && c.agg != "sum") {
    throw std::invalid_argument("--agg must be median, mean, min, max or sum");
  }
  std::map<std::string, std::map<std::string, std::vector<double>>> cells;
  std::vector<std::string> row_order, col_order;
  std::string fkey, fval;
  if (!c.filter.empty()) {
    const auto eq = c.filter.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--filter is FIELD=VALUE");
    fkey = c.filter.substr(0, eq);
    fval = c.filter.substr(eq + 1);
  }
  for (const auto& rec : doc["cases"]) {
    if (!fkey.empty() && cell_key(rec, fkey) != fval) continue;
    const std::string r = cell_key(rec, c.rows), col = cell_key(rec, c.cols);
    const nlohmann::json* v = lookup(rec, c.value);
    if (v == nullptr || !v->is_number())
      throw std::invalid_argument(fmt::format("records have no number '{}'", c.value));
    if (std::find(row_order.begin(), row_order.end(), r) == row_order.end()) row_order.push_back(r);
    if (std::find(col_order.begin(), col_order.end(), col) == col_order.end())
      col_order.push_back(col);
    cells[r][col].push_back(v->get<double>() * c.scale);
  }
  fmt::print("| {} \\ {} |", c.rows, c.cols);
  for (const auto& col : col_order) fmt::print(" {} |", col);
  fmt::print("\n|---|");
  for (std::size_t i = 0; i < col_order.size(); ++i) fmt::print("---:|");
  fmt::print("\n");
  for (const auto& r : row_order) {
    fmt::print("| {} |", r);
    for (const auto& col : col_order) {
      auto it = cells[r].find(col);
      if (it == cells[r].end()) {
        fmt::print(" n/a |");
        continue;
      }
      std::vector<double> v = it->second;
      double out = 0;
      if (c.agg == "median") out = TimeSummary{v}.median();
      if (c.agg == "min") out = TimeSummary{v}.min();
      if (c.agg == "max") out = TimeSummary{v}.max();
      if (c.agg == "sum" || c.agg == "mean") {
        for (double x : v) out += x;
        if (c.agg == "mean") out /= static_cast<double>(v.size());
      }
      fmt::print(" {:.{}g} |", out, c.digits);
    }
    fmt::print("\n");
  }
  fmt::print("\n{} of {} over the records in each cell; rows {}, columns {}.\n", c.agg, c.value,
             c.rows, c.cols);
}

}  // namespace

void add_run(CLI::App& app, int argc, char** argv) {
  auto c = std::make_shared<RunCommand>();
  for (int i = 0; i < argc; ++i) c->command_line += (i ? " " : "") + std::string(argv[i]);
  auto* cmd = app.add_subcommand(
      "run",
      "Run a config's sweep into a results file (resumes; Ctrl-C stops after the current case)");
  cmd->add_option("config", c->config, "Experiment config (JSON)")->required();
  cmd->add_flag("--force", c->force, "Rerun cases already in the results file");
  cmd->add_flag("--explain", c->explain,
                "Print every config key with its default, and the expanded cases; run nothing");
  cmd->add_flag("--quiet", c->quiet, "No progress on stderr");
  cmd->add_option(
      "--shard", c->shard,
      "I/N: run only the cases whose index in the expanded sweep is I mod N (0 <= I < N), "
      "into OUTPUT.shard-I-of-N.json; combine the N files with drc merge");
  cmd->callback([c] { run(*c); });

  auto t = std::make_shared<TableCommand>();
  auto* tab = app.add_subcommand("table", "Print a markdown table from a results file");
  tab->add_option("results", t->results, "Results file (JSON)")->required();
  tab->add_option("--rows", t->rows, "Field for rows (kernel, scene, dims, view, threads, ...)")
      ->capture_default_str();
  tab->add_option("--cols", t->cols, "Field for columns")->capture_default_str();
  tab->add_option("--value", t->value, "Dotted path of the number in each record")
      ->capture_default_str();
  tab->add_option("--agg", t->agg, "median, mean, min, max or sum over the records of a cell")
      ->capture_default_str();
  tab->add_option("--filter", t->filter, "Only records with FIELD=VALUE (e.g. threads=1)");
  tab->add_option("--scale", t->scale, "Multiply values (e.g. 1000 for ms)")
      ->capture_default_str()
      ->check(number_in(-1e300, 1e300));
  tab->add_option("--digits", t->digits, "Significant digits")
      ->capture_default_str()
      ->check(integer_in(1, 17));
  tab->callback([t] { table(*t); });
}

}  // namespace drc::cli
