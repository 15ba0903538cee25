// libFuzzer target: the experiment config reader (strict JSON, then every key, axis and case
// check of parse_config); a refusal is fine, a crash or a hang not.
#include "harness/experiment/config.hpp"
#include "harness/io/json_reader.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  fuzz::refuse_ok([&] {
    const nlohmann::json j =
        parse_json_strict(std::string_view(reinterpret_cast<const char*>(data), size));
    const Config c = parse_config(j);
    fuzz::check(!c.cases.empty());
  });
  return 0;
}
