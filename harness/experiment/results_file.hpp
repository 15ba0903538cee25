// Reading results files for the tools that summarise them (drc table, drc export, drc compare):
// one reader that refuses what is not a results file with one line, and one way to name a
// record's fields (dims as 128^3, view by its label, any dotted path).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace drc {

/// Parses and checks a results file (an object with an integer schema_version, an experiment
/// and a list of case records). Throws std::runtime_error with one line naming the file.
nlohmann::json read_results_file(const std::string& path);

/// The value at a dotted path ("time.median_s") of a record, or null.
const nlohmann::json* record_field(const nlohmann::json& record, const std::string& path);

/// A field of a record as text: `dims` as N^3 or XxYxZ, `view` as its label, strings bare,
/// other values as JSON. Throws std::invalid_argument when the record has no such field.
std::string field_text(const nlohmann::json& record, const std::string& field);

/// FIELD=VALUE filters (all must hold). Throws std::invalid_argument on a malformed filter.
struct RecordFilter {
  std::vector<std::pair<std::string, std::string>> terms;
  explicit RecordFilter(const std::vector<std::string>& specs);
  bool accepts(const nlohmann::json& record) const;
};

/// The timing samples of a record (time.all_s), empty if it has none.
std::vector<double> record_samples(const nlohmann::json& record);

/// The samples of a record grouped by the round that measured them. A record of R > 1 rounds
/// (time.rounds) with `repetitions` r (case.timing.repetitions) holds r samples of each round in
/// order, the last round's adaptive batches after its own: rounds 1..R-1 get r samples each and
/// round R the rest. A record without rounds is one group. Throws std::invalid_argument naming the
/// case when the samples cannot be R such groups.
std::vector<std::vector<double>> record_rounds(const nlohmann::json& record);

}  // namespace drc
