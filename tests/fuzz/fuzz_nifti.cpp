// libFuzzer target: parse_nifti on arbitrary bytes (gzip-wrapped or not); a .hdr/.img pair gets
// the input itself as its image file.
#include "harness/io/load_nifti.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  const ByteSpan in = fuzz::input(data, size);
  LoadOptions opt;
  opt.path = "fuzz.hdr";
  opt.max_bytes = fuzz::kBudget;
  opt.read_companion = [in](const std::string&, std::uint64_t max_bytes) {
    if (in.size() > max_bytes) throw LoadError("companion past the budget");
    return Bytes(in.begin(), in.end());
  };
  fuzz::refuse_ok([&] {
    const LoadedVolume l = parse_nifti(in, opt);
    fuzz::check(l.volume.byte_size() <= fuzz::kBudget);
    l.volume.range();
  });
  return 0;
}
