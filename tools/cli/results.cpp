// drc table, drc export and drc compare: results files into tables that show their spread, into
// CSV, and into a comparison of two runs case by case. They read results files only
// (harness/experiment/results_file.hpp) and refuse anything else with one line.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "harness/experiment/provenance.hpp"
#include "harness/experiment/results_file.hpp"
#include "harness/experiment/stats.hpp"
#include "harness/io/atomic_file.hpp"
#include "harness/io/image_io.hpp"
#include "tools/cli/commands.hpp"
#include "tools/cli/options.hpp"

namespace drc::cli {

namespace {

using nlohmann::json;

std::vector<std::string> split_fields(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string f;
  while (std::getline(in, f, ','))
    if (!f.empty()) out.push_back(f);
  return out;
}

bool is_time_path(const std::string& path) {
  return path.size() > 2 && path.compare(path.size() - 2, 2, "_s") == 0;
}

// Scale and unit name for a value: seconds are shown in --unit (default ms), others as they are.
std::pair<double, std::string> unit_of(const std::string& path, const std::string& unit) {
  if (!is_time_path(path)) return {1.0, ""};
  if (unit == "s") return {1.0, "s"};
  if (unit == "ms") return {1e3, "ms"};
  if (unit == "us") return {1e6, "us"};
  throw std::invalid_argument("--unit must be s, ms or us");
}

// ---------------------------------------------------------------- drc table

struct TableCommand {
  std::string results, rows = "kernel", cols = "dims", value = "time.median_s", agg = "median";
  std::vector<std::string> filters;
  std::string spread = "auto", unit = "ms";
  double scale = 1.0;
  int digits = 4;
};

struct Cell {
  std::vector<double> values;   // the value of each record
  std::vector<double> samples;  // a single record's timing samples
  bool noisy = false, impossible = false;
};

std::string format_cell(const Cell& cell, const TableCommand& c, double scale) {
  const std::vector<double>& v = cell.values;
  double out = 0;
  if (c.agg == "median") out = stats::median(v);
  if (c.agg == "min") out = *std::min_element(v.begin(), v.end());
  if (c.agg == "max") out = *std::max_element(v.begin(), v.end());
  if (c.agg == "sum" || c.agg == "mean") {
    for (double x : v) out += x;
    if (c.agg == "mean") out /= static_cast<double>(v.size());
  }
  const int d = c.digits;
  std::string text = fmt::format("{:.{}g}", out * scale, d);
  const bool timing = c.value == "time.median_s";
  std::string spread = c.spread == "auto" ? (timing ? "ci" : "iqr") : c.spread;
  if (spread == "ci" && !(v.size() == 1 && !cell.samples.empty())) spread = "iqr";
  if (spread == "ci") {
    const stats::Interval i = stats::median_interval(cell.samples);
    text += fmt::format(" [{:.{}g}, {:.{}g}] n={}", i.lo * scale, d, i.hi * scale, d,
                        cell.samples.size());
  } else if (spread == "iqr") {
    if (v.size() > 1) {
      text += fmt::format(" (IQR {:.{}g}-{:.{}g}) n={}", stats::quantile(v, 0.25) * scale, d,
                          stats::quantile(v, 0.75) * scale, d, v.size());
    } else {
      text += " n=1";
    }
  }
  if (cell.noisy) text += " ~";
  return text;
}

void table(const TableCommand& c) {
  const json doc = read_results_file(c.results);
  if (c.agg != "median" && c.agg != "mean" && c.agg != "min" && c.agg != "max" && c.agg != "sum")
    throw std::invalid_argument("--agg must be median, mean, min, max or sum");
  if (c.spread != "auto" && c.spread != "ci" && c.spread != "iqr" && c.spread != "none")
    throw std::invalid_argument("--spread must be auto, ci, iqr or none");
  if (c.digits < 1 || c.digits > 17) throw std::invalid_argument("--digits must be in [1, 17]");
  const RecordFilter filter(c.filters);
  const auto [unit_scale, unit] = unit_of(c.value, c.unit);
  const double scale = unit_scale * c.scale;
  std::map<std::string, std::map<std::string, Cell>> cells;
  std::vector<std::string> row_order, col_order;
  std::size_t used = 0;
  for (const json& rec : doc["cases"]) {
    if (!filter.accepts(rec)) continue;
    const std::string r = field_text(rec, c.rows), col = field_text(rec, c.cols);
    const json* v = record_field(rec, c.value);
    if (v == nullptr || !v->is_number())
      throw std::invalid_argument(fmt::format("records have no number '{}'", c.value));
    if (std::find(row_order.begin(), row_order.end(), r) == row_order.end()) row_order.push_back(r);
    if (std::find(col_order.begin(), col_order.end(), col) == col_order.end())
      col_order.push_back(col);
    Cell& cell = cells[r][col];
    cell.values.push_back(v->get<double>());
    cell.samples = record_samples(rec);
    cell.noisy = cell.noisy || rec.value("noisy", false);
    ++used;
  }
  if (used == 0) throw std::invalid_argument("no record passes the filters");
  std::string out = fmt::format("| {} \\ {} |", c.rows, c.cols);
  for (const auto& col : col_order) out += fmt::format(" {} |", col);
  out += "\n|---|";
  for (std::size_t i = 0; i < col_order.size(); ++i) out += "---:|";
  out += "\n";
  bool any_noisy = false;
  for (const auto& r : row_order) {
    out += fmt::format("| {} |", r);
    for (const auto& col : col_order) {
      auto it = cells[r].find(col);
      if (it == cells[r].end()) {
        out += " n/a |";
        continue;
      }
      any_noisy = any_noisy || it->second.noisy;
      out += " " + format_cell(it->second, c, scale) + " |";
    }
    out += "\n";
  }
  out += fmt::format("\n{} of {}{} over the records of each cell; rows {}, columns {}", c.agg,
                     c.value, unit.empty() ? "" : " in " + unit, c.rows, c.cols);
  for (const auto& [f, v] : filter.terms) out += fmt::format("; {}={}", f, v);
  out +=
      ". [lo, hi] n=: the 95 % interval of one record's median and its samples; IQR n=: the "
      "spread of the cell's records.";
  if (any_noisy) out += " ~: a record of the cell is noisy (its interval never settled).";
  fmt::print("{}\n", out);
}

// ---------------------------------------------------------------- drc export

struct ExportCommand {
  std::string results, out;
  bool csv = false;
};

// The columns of drc export --csv, documented in the README (Results files).
const std::vector<std::pair<std::string, std::string>>& csv_columns() {
  static const std::vector<std::pair<std::string, std::string>> cols = {
      {"experiment", ""},
      {"id", "id"},
      {"scene", "scene"},
      {"kernel", "kernel"},
      {"dims", "dims"},
      {"view", "view"},
      {"direction", "view.direction"},
      {"threads", "threads"},
      {"threads_used", "threads_used"},
      {"grain", "grain"},
      {"partitioner", "partitioner"},
      {"threshold", "threshold"},
      {"early_termination", "early_termination"},
      {"skip", "skip"},
      {"projection", "effects.projection"},
      {"n", ""},
      {"median_s", "time.median_s"},
      {"ci_lo_s", ""},
      {"ci_hi_s", ""},
      {"ci_coverage", "time.ci_coverage"},
      {"q1_s", ""},
      {"q3_s", ""},
      {"min_s", "time.min_s"},
      {"max_s", "time.max_s"},
      {"first_frame_s", "first_frame_s"},
      {"prepare_s", "prepare_s"},
      {"noisy", "noisy"},
      {"busy", "noise.busy"},
      {"load_before", ""},
      {"load_after", ""},
      {"rays_hit", "rays.hit"},
      {"voxels_tested", "visits.tested"},
      {"voxels_proven_empty", "visits.proven_empty"},
      {"voxels_decided", "visits.decided"},
      {"verified", "verify.ok"},
      {"git_commit", ""},
      {"git_dirty", ""},
      {"cpu", ""},
      {"host", ""},
      {"date", ""},
  };
  return cols;
}

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string csv_value(const json* v) {
  if (v == nullptr || v->is_null()) return "";
  if (v->is_string()) return v->get<std::string>();
  if (v->is_boolean()) return v->get<bool>() ? "true" : "false";
  if (v->is_number_float()) return fmt::format("{:.9g}", v->get<double>());
  return v->dump();
}

void export_results(const ExportCommand& c) {
  if (!c.csv) throw std::invalid_argument("drc export needs a format: --csv");
  register_input(c.results);
  if (!c.out.empty()) check_outputs({c.out});  // before any work
  const json doc = read_results_file(c.results);
  std::string out;
  for (std::size_t i = 0; i < csv_columns().size(); ++i)
    out += (i ? "," : "") + csv_columns()[i].first;
  out += "\n";
  for (const json& rec : doc["cases"]) {
    const std::vector<double> s = record_samples(rec);
    const stats::Interval ci = stats::median_interval(s);
    const json ctx = context_of(doc, rec);
    std::vector<std::string> row;
    for (const auto& [name, path] : csv_columns()) {
      std::string v;
      if (name == "experiment") {
        v = doc["experiment"].get<std::string>();
      } else if (name == "dims" || name == "view") {
        try {
          v = field_text(rec, name);
        } catch (const std::invalid_argument&) {
        }
      } else if (name == "n") {
        v = std::to_string(s.size());
      } else if (name == "ci_lo_s" || name == "ci_hi_s" || name == "q1_s" || name == "q3_s") {
        if (!s.empty()) {
          const double x = name == "ci_lo_s"   ? ci.lo
                           : name == "ci_hi_s" ? ci.hi
                           : name == "q1_s"    ? stats::quantile(s, 0.25)
                                               : stats::quantile(s, 0.75);
          v = fmt::format("{:.9g}", x);
        }
      } else if (name == "ci_coverage" && record_field(rec, path) == nullptr && !s.empty()) {
        v = fmt::format("{:.9g}", ci.coverage);
      } else if (name == "load_before" || name == "load_after") {
        const json* l = record_field(rec, "noise." + name);
        if (l != nullptr && l->is_array() && !l->empty()) v = csv_value(&(*l)[0]);
      } else if (path.empty()) {
        v = ctx.is_object() && ctx.contains(name) ? csv_value(&ctx[name]) : "";
      } else {
        v = csv_value(record_field(rec, path));
      }
      row.push_back(csv_quote(v));
    }
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + row[i];
    out += "\n";
  }
  if (c.out.empty()) {
    std::fwrite(out.data(), 1, out.size(), stdout);
  } else {
    write_text_atomic(c.out, out);
  }
}

// ---------------------------------------------------------------- drc compare

struct CompareCommand {
  std::string a, b, by;
  std::vector<std::string> filters, filters_a, filters_b;
  double alpha = 0.05;
  double noise_threshold_pct = 0;  // --noise-threshold: changes inside +-P % are not verdicts
  double fail_if_slower_pct = 0;
  bool gate_given = false;
  bool quiet = false;
  std::string unit = "auto";  // --unit: auto, rounds or samples (the replicates of the tests)
};

// The smallest two-sided p-value the exact U test can give for samples of na and nb values: two
// over the number of ways to split them. Per-round medians of a few rounds may never reach alpha.
double smallest_p(std::size_t na, std::size_t nb) {
  double ways = 1;  // C(na + nb, na), grown term by term
  for (std::size_t i = 1; i <= na; ++i)
    ways = ways * static_cast<double>(nb + i) / static_cast<double>(i);
  return std::min(1.0, 2 / ways);
}

// The replicates of one record for the tests. Samples of one round share the host's state (a
// co-tenant slows a whole batch), so with rounds the round, not the sample, is the independent
// unit: each round contributes the median of its samples. `rounds` asks for that and refuses a
// pair whose rounds cannot reach alpha; `auto` uses rounds when both records have enough.
struct Replicates {
  std::vector<double> a, b;
  bool rounds = false;
};

Replicates replicates(const json& ra, const json& rb, const std::string& unit, double alpha,
                      const std::string& key) {
  Replicates out;
  if (unit == "samples") {
    out.a = record_samples(ra);
    out.b = record_samples(rb);
    return out;
  }
  const auto ga = record_rounds(ra), gb = record_rounds(rb);
  const bool enough = ga.size() > 1 && gb.size() > 1 && smallest_p(ga.size(), gb.size()) < alpha;
  if (!enough) {
    if (unit == "rounds") {
      throw std::invalid_argument(fmt::format(
          "case {}: {} rounds in A and {} in B: the U test of per-round medians cannot reach "
          "alpha {} (measure with timing.rounds >= 4, or --unit samples)",
          key, ga.size(), gb.size(), alpha));
    }
    out.a = record_samples(ra);
    out.b = record_samples(rb);
    return out;
  }
  for (const auto& g : ga)
    if (!g.empty()) out.a.push_back(stats::median(g));
  for (const auto& g : gb)
    if (!g.empty()) out.b.push_back(stats::median(g));
  out.rounds = true;
  return out;
}

// The records of one file by their matching key; a key that two records share is refused.
std::map<std::string, const json*> keyed(const json& doc, const std::string& name,
                                         const std::vector<std::string>& by,
                                         const RecordFilter& filter) {
  std::map<std::string, const json*> out;
  for (const json& rec : doc["cases"]) {
    if (!filter.accepts(rec)) continue;
    std::string key;
    if (by.empty()) {
      key = rec["id"].get<std::string>();
    } else {
      for (const std::string& f : by) key += (key.empty() ? "" : " | ") + field_text(rec, f);
    }
    if (!out.emplace(key, &rec).second) {
      throw std::invalid_argument(fmt::format(
          "{}: two records match '{}' (cases {} and {}): add fields to --by or a "
          "--filter",
          name, key, out[key]->value("id", std::string()), rec["id"].get<std::string>()));
    }
  }
  return out;
}

void compare(const CompareCommand& c) {
  const json a = read_results_file(c.a), b = read_results_file(c.b);
  if (a["schema_version"] != b["schema_version"]) {
    throw std::invalid_argument(
        fmt::format("'{}' has schema_version {} and '{}' {}: compare files of one schema version",
                    c.a, a["schema_version"].dump(), c.b, b["schema_version"].dump()));
  }
  if (!(c.alpha > 0 && c.alpha < 1)) throw std::invalid_argument("--alpha must be in (0, 1)");
  std::optional<double> gate;
  if (c.gate_given) {
    if (!(c.fail_if_slower_pct >= 0))
      throw std::invalid_argument("--fail-if-slower is a percentage >= 0");
    gate = c.fail_if_slower_pct;
  }
  const std::vector<std::string> by = split_fields(c.by);
  std::vector<std::string> fa = c.filters, fb = c.filters;
  fa.insert(fa.end(), c.filters_a.begin(), c.filters_a.end());
  fb.insert(fb.end(), c.filters_b.begin(), c.filters_b.end());
  const auto ka = keyed(a, c.a, by, RecordFilter(fa));
  const auto kb = keyed(b, c.b, by, RecordFilter(fb));
  std::vector<std::string> common;
  for (const auto& [key, rec] : ka)
    if (kb.count(key)) common.push_back(key);
  if (common.empty()) {
    throw std::invalid_argument(
        fmt::format("'{}' ({} records) and '{}' ({} records) have no case in common{}", c.a,
                    ka.size(), c.b, kb.size(), by.empty() ? " by id (try --by)" : " by --by"));
  }
  // Keep A's order.
  std::vector<std::string> order;
  for (const json& rec : a["cases"]) {
    for (const auto& key : common)
      if (ka.at(key) == &rec) order.push_back(key);
  }
  if (!(c.noise_threshold_pct >= 0 && c.noise_threshold_pct < 100))
    throw std::invalid_argument("--noise-threshold is a percentage in [0, 100)");
  const double band = c.noise_threshold_pct / 100;
  std::size_t faster = 0, slower = 0, same = 0, within_noise = 0, gate_failures = 0;
  std::vector<double> ratios;
  std::string out = fmt::format(
      "| case | A median ms | B median ms | B/A | 95 % interval | p | verdict |\n"
      "|---|---:|---:|---:|---|---:|---|\n");
  const double limit = gate ? 1 + *gate / 100 : 0;
  if (c.unit != "auto" && c.unit != "rounds" && c.unit != "samples")
    throw std::invalid_argument("--unit must be auto, rounds or samples");
  std::size_t by_rounds = 0;
  for (const std::string& key : order) {
    const Replicates rep = replicates(*ka.at(key), *kb.at(key), c.unit, c.alpha, key);
    const std::vector<double>& sa = rep.a;
    const std::vector<double>& sb = rep.b;
    if (sa.empty() || sb.empty()) continue;
    if (rep.rounds) ++by_rounds;
    const char* n_unit = rep.rounds ? " rounds" : "";
    const double ma = stats::median(sa), mb = stats::median(sb);
    const double ratio = ma > 0 ? mb / ma : 0;
    const stats::MannWhitney u = stats::mann_whitney_u(sa, sb);
    const stats::Interval ci = stats::bootstrap_ratio_of_medians(sa, sb);
    // Significant: the U test rejects at alpha and the interval of the ratio excludes 1. A verdict
    // also needs the whole interval outside the noise band [1 - t, 1 + t] (criterion.rs's
    // noise_threshold): a significant change smaller than the machine's run-to-run drift is
    // reported as within the noise, not as faster or slower.
    const bool significant = u.p < c.alpha && (ci.hi < 1 || ci.lo > 1);
    const bool outside_band = ci.hi < 1 - band || ci.lo > 1 + band;
    std::string verdict = "no significant difference";
    if (significant && !outside_band) {
      verdict = fmt::format("no significant difference (within the {}% noise threshold)",
                            c.noise_threshold_pct);
      ++same;
      ++within_noise;
    } else if (significant && ratio < 1) {
      verdict = "faster";
      ++faster;
    } else if (significant && ratio > 1) {
      verdict = "slower";
      ++slower;
      if (gate && ratio > limit) {
        verdict += fmt::format(" (over {}%)", *gate);
        ++gate_failures;
      }
    } else {
      ++same;
    }
    const bool noisy = ka.at(key)->value("noisy", false) || kb.at(key)->value("noisy", false);
    if (noisy) verdict += ", noisy";
    if (ratio > 0) ratios.push_back(ratio);
    out += fmt::format(
        "| {} | {:.4g} (n={}{}) | {:.4g} (n={}{}) | {:.3f} | [{:.3f}, {:.3f}] | {:.3g} | {} |\n",
        key, 1e3 * ma, sa.size(), n_unit, 1e3 * mb, sb.size(), n_unit, ratio, ci.lo, ci.hi, u.p,
        verdict);
  }
  const std::size_t n = faster + slower + same;
  const double gm = stats::geometric_mean(ratios);
  std::string summary = fmt::format(
      "{} cases compared (B = {} against A = {}{}): {} faster, {} slower, {} no significant "
      "difference ({:.0f} %); geometric mean of B/A {:.3f}. Mann-Whitney U at alpha {}, bootstrap "
      "95 % interval of the ratio of medians; a verdict needs both{}.",
      n, c.b, c.a, by.empty() ? ", matched by id" : ", matched by " + c.by, faster, slower, same,
      n ? 100.0 * static_cast<double>(same) / static_cast<double>(n) : 0.0, gm, c.alpha,
      band > 0 ? fmt::format(" and the interval outside +-{}% ({} significant changes within it)",
                             c.noise_threshold_pct, within_noise)
               : "");
  if (by_rounds > 0)
    summary += fmt::format(
        " Replicates: the per-round medians for {} of the {} pairs (measured in rounds: samples "
        "of one round share the host's state), the samples for the others.",
        by_rounds, n);
  if (ka.size() > common.size() || kb.size() > common.size())
    summary += fmt::format(" Unmatched: {} of A, {} of B.", ka.size() - common.size(),
                           kb.size() - common.size());
  // Most verdicts one way: the machine may have drifted between the runs (a co-tenant on a shared
  // host slows every case alike and load averages inside the VM do not see it). Said, not hidden;
  // only for cases matched by id (the same cases): pairs matched by --by differ on purpose.
  const std::size_t verdicts = faster + slower;
  if (by.empty() && n >= 4 && 4 * verdicts >= n && 10 * std::max(faster, slower) >= 9 * verdicts) {
    summary += fmt::format(
        " Note: {} of the {} verdicts say {} (geometric mean {:.3f}): when A and B run the same "
        "code, that is the machine drifting between the runs, not the cases; rerun both side by "
        "side.",
        std::max(faster, slower), verdicts, faster > slower ? "faster" : "slower", gm);
  }
  if (!c.quiet) fmt::print("{}\n", out);
  fmt::print("{}\n", summary);
  if (gate) {
    if (gate_failures > 0 || gm > limit) {
      std::fprintf(stderr,
                   "drc compare: regression: %zu cases significantly slower by more than %g %%, "
                   "geometric mean %.3f\n",
                   gate_failures, *gate, gm);
      set_exit_code(1);
    }
  }
}

}  // namespace

void add_results(CLI::App& app) {
  auto t = std::make_shared<TableCommand>();
  auto* tab = app.add_subcommand(
      "table", "Print a markdown table from a results file: each cell's value with its spread");
  tab->add_option("results", t->results, "Results file (JSON)")->required();
  tab->add_option("--rows", t->rows, "Field for rows (kernel, scene, dims, view, threads, ...)")
      ->capture_default_str();
  tab->add_option("--cols", t->cols, "Field for columns")->capture_default_str();
  tab->add_option("--value", t->value, "Dotted path of the number in each record")
      ->capture_default_str();
  tab->add_option("--agg", t->agg, "median, mean, min, max or sum over the records of a cell")
      ->capture_default_str();
  tab->add_option("--filter", t->filters,
                  "Only records with FIELD=VALUE (e.g. threads=1); repeat for several, all must "
                  "hold");
  tab->add_option("--spread", t->spread,
                  "auto (interval of the median for one record's time, else IQR over the "
                  "cell's records), ci, iqr or none")
      ->capture_default_str();
  tab->add_option("--unit", t->unit, "Unit of values in seconds (paths ending in _s): s, ms, us")
      ->capture_default_str();
  tab->add_option("--scale", t->scale, "Multiply values further")
      ->capture_default_str()
      ->check(number_in(-1e300, 1e300));
  tab->add_option("--digits", t->digits, "Significant digits")
      ->capture_default_str()
      ->check(integer_in(1, 17));
  tab->callback([t] { table(*t); });

  auto e = std::make_shared<ExportCommand>();
  auto* exp = app.add_subcommand(
      "export", "Write a results file as CSV: one flat row per case (columns: README)");
  exp->add_option("results", e->results, "Results file (JSON)")->required();
  exp->add_flag("--csv", e->csv, "Comma-separated values with a header row")->required();
  exp->add_option("--out", e->out, "CSV file (default: stdout)");
  exp->callback([e] { export_results(*e); });

  auto c = std::make_shared<CompareCommand>();
  auto* cmp = app.add_subcommand(
      "compare",
      "Compare two results files case by case: ratio of medians B/A with a bootstrap 95 % "
      "interval, Mann-Whitney U, a verdict per case and a geometric-mean summary");
  cmp->add_option("a", c->a, "Results file A (the reference)")->required();
  cmp->add_option("b", c->b, "Results file B (compared with A)")->required();
  cmp->add_option("--by", c->by,
                  "Match cases by these comma-separated fields (e.g. kernel,scene,dims,view) "
                  "instead of by id");
  cmp->add_option("--filter", c->filters, "FIELD=VALUE for the records of both files (repeatable)");
  cmp->add_option("--filter-a", c->filters_a, "FIELD=VALUE for the records of A only");
  cmp->add_option("--filter-b", c->filters_b, "FIELD=VALUE for the records of B only");
  cmp->add_option("--alpha", c->alpha, "Significance level of the U test")
      ->capture_default_str()
      ->check(number_in(1e-12, 0.5));
  cmp->add_option("--noise-threshold", c->noise_threshold_pct,
                  "P: a significant change whose 95 % interval reaches into +-P % of 1 is 'no "
                  "significant difference (within the noise threshold)' (criterion.rs's "
                  "noise_threshold; default 0: every significant change is a verdict)")
      ->capture_default_str()
      ->check(number_in(0, 99));
  auto* gate_opt =
      cmp->add_option("--fail-if-slower", c->fail_if_slower_pct,
                      "P: exit 1 when a case is significantly slower by more than P percent or the "
                      "geometric mean of B/A exceeds 1 + P/100")
          ->check(number_in(0, 1e6));
  cmp->add_option("--unit", c->unit,
                  "Replicates of the U test and the bootstrap: rounds (the median of each "
                  "timing.rounds pass; refused if a pair's rounds cannot reach alpha), samples, or "
                  "auto (rounds when both records have enough, else samples)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "rounds", "samples"}));
  cmp->add_flag("--quiet", c->quiet, "Only the summary line");
  cmp->callback([c, gate_opt] {
    c->gate_given = gate_opt->count() > 0;
    compare(*c);
  });
}

}  // namespace drc::cli
