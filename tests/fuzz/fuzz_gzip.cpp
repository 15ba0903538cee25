// libFuzzer target: gunzip under a bound, with and without an exact size, and gunzip_prefix.
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace drc;
  const ByteSpan in = fuzz::input(data, size);
  constexpr std::uint64_t kBound = 1 << 20;
  fuzz::refuse_ok([&] { fuzz::check(gunzip(in, kBound).size() <= kBound); });
  fuzz::refuse_ok([&] { fuzz::check(gunzip(in, kBound, size % 4096).size() == size % 4096); });
  fuzz::check(gunzip_prefix(in, 100).size() <= 100);
  return 0;
}
