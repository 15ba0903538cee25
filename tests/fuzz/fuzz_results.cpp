// libFuzzer target: the results reader behind drc table/export/compare (and drc run's check of
// what is at its output): strict JSON (duplicate keys refused), then every field accessor over
// every record; a refusal is fine, a crash not.
#include "harness/experiment/results_file.hpp"
#include "harness/io/json_reader.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  fuzz::refuse_ok([&] {
    const nlohmann::json doc =
        parse_json_strict(std::string_view(reinterpret_cast<const char*>(data), size));
    if (!doc.is_object() || !doc.contains("cases") || !doc["cases"].is_array()) return;
    static const char* fields[] = {"kernel", "dims", "view", "threads", "time.median_s", "x.y"};
    const RecordFilter filter({"threads=1"});
    for (const nlohmann::json& rec : doc["cases"]) {
      for (const char* f : fields) {
        try {
          (void)field_text(rec, f);
        } catch (const std::invalid_argument&) {
        }
        (void)record_field(rec, f);
      }
      (void)filter.accepts(rec);
      (void)record_samples(rec);
    }
  });
  return 0;
}
