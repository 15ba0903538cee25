// libFuzzer target: parse_nrrd on arbitrary bytes; a detached header gets the input itself as its
// data file, so the detached path is fuzzed too.
#include "harness/io/load_nrrd.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  const ByteSpan in = fuzz::input(data, size);
  LoadOptions opt;
  opt.path = "fuzz.nhdr";
  opt.max_bytes = fuzz::kBudget;
  opt.read_companion = [in](const std::string&, std::uint64_t max_bytes) {
    if (in.size() > max_bytes) throw LoadError("companion past the budget");
    return Bytes(in.begin(), in.end());
  };
  fuzz::refuse_ok([&] {
    const LoadedVolume l = parse_nrrd(in, opt);
    fuzz::check(l.volume.byte_size() <= fuzz::kBudget);
    fuzz::check(l.volume.voxel_count() > 0);
    l.volume.range();
  });
  return 0;
}
