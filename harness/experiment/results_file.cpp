#include "harness/experiment/results_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include "harness/io/json_reader.hpp"

namespace drc {

using nlohmann::json;

json read_results_file(const std::string& path) {
  json doc;
  try {
    doc = read_json_file(path);  // a regular file (a FIFO never blocks), no duplicate keys
  } catch (const ConfigError& e) {
    throw std::runtime_error(fmt::format("results file '{}': {}", path, e.what()));
  }
  const auto not_results = [&](const std::string& why) {
    return std::runtime_error(
        fmt::format("'{}' is not a drc results file ({}; drc run writes them)", path, why));
  };
  if (!doc.is_object()) throw not_results("not a JSON object");
  if (!doc.contains("schema_version") || !doc["schema_version"].is_number_integer())
    throw not_results("no integer schema_version");
  if (!doc.contains("experiment") || !doc["experiment"].is_string())
    throw not_results("no experiment");
  if (!doc.contains("cases") || !doc["cases"].is_array()) throw not_results("no list of cases");
  for (std::size_t i = 0; i < doc["cases"].size(); ++i) {
    const json& rec = doc["cases"][i];
    if (!rec.is_object() || !rec.contains("id") || !rec["id"].is_string())
      throw not_results(fmt::format("case {} is not a record with an id", i));
  }
  return doc;
}

const json* record_field(const json& rec, const std::string& path) {
  const json* cur = &rec;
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

std::string field_text(const json& rec, const std::string& field) {
  const auto missing = [&] {
    return std::invalid_argument(fmt::format("records have no field '{}'", field));
  };
  if (field == "dims") {
    const json* d = record_field(rec, "dims");
    if (d == nullptr || !d->is_array() || d->size() != 3) throw missing();
    for (const json& x : *d)
      if (!x.is_number_integer()) throw missing();
    const long x = (*d)[0].get<long>(), y = (*d)[1].get<long>(), z = (*d)[2].get<long>();
    return x == y && y == z ? fmt::format("{}^3", x) : fmt::format("{}x{}x{}", x, y, z);
  }
  if (field == "view") {
    const json* v = record_field(rec, "view.label");
    if (v == nullptr || !v->is_string()) throw missing();
    return v->get<std::string>();
  }
  const json* v = record_field(rec, field);
  if (v == nullptr) throw missing();
  return v->is_string() ? v->get<std::string>() : v->dump();
}

RecordFilter::RecordFilter(const std::vector<std::string>& specs) {
  for (const std::string& f : specs) {
    const auto eq = f.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument(fmt::format("--filter '{}': expected FIELD=VALUE", f));
    terms.emplace_back(f.substr(0, eq), f.substr(eq + 1));
  }
}

bool RecordFilter::accepts(const json& rec) const {
  for (const auto& [field, value] : terms) {
    try {
      if (field_text(rec, field) != value) return false;
    } catch (const std::invalid_argument&) {
      return false;
    }
  }
  return true;
}

std::vector<double> record_samples(const json& rec) {
  std::vector<double> out;
  const json* all = record_field(rec, "time.all_s");
  if (all == nullptr || !all->is_array()) return out;
  for (const json& x : *all)
    if (x.is_number()) out.push_back(x.get<double>());
  return out;
}

std::vector<std::vector<double>> record_rounds(const json& rec) {
  std::vector<double> all = record_samples(rec);
  const json* rounds = record_field(rec, "time.rounds");
  const json* reps = record_field(rec, "case.timing.repetitions");
  const std::int64_t r =
      rounds != nullptr && rounds->is_number_integer() ? rounds->get<std::int64_t>() : 1;
  if (r <= 1) return {std::move(all)};
  const std::int64_t per =
      reps != nullptr && reps->is_number_integer() ? reps->get<std::int64_t>() : 0;
  if (per < 1 || static_cast<std::int64_t>(all.size()) < r * per) {
    throw std::invalid_argument(
        fmt::format("case {}: {} samples cannot be {} rounds of case.timing.repetitions {}",
                    rec.value("id", std::string("?")), all.size(), r, per));
  }
  std::vector<std::vector<double>> out(static_cast<std::size_t>(r));
  for (std::size_t i = 0; i < all.size(); ++i)
    out[std::min(i / static_cast<std::size_t>(per), out.size() - 1)].push_back(all[i]);
  return out;
}

}  // namespace drc
