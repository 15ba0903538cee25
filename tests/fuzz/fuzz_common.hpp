// Shared by the libFuzzer targets: the input as a byte span, a small memory budget (so a lying
// header is refused, not obeyed), and the rule that refusing input is fine but nothing else is.
#pragma once
#include <cstddef>
#include <cstdint>
#include <exception>
#include <span>

#include "harness/io/load_common.hpp"

namespace drc::fuzz {

inline constexpr std::uint64_t kBudget = std::uint64_t{32} << 20;

inline ByteSpan input(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const std::byte*>(data), size};
}

/// Runs f; a thrown std::exception is a refusal (the contract), anything else escapes and
/// libFuzzer reports it, as do the sanitizers.
template <class F>
void refuse_ok(F&& f) {
  try {
    f();
  } catch (const std::exception&) {
  }
}

/// Checks an invariant the parsers promise on success; a violation aborts (a finding).
inline void check(bool ok) {
  if (!ok) __builtin_trap();
}

}  // namespace drc::fuzz
