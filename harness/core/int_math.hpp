// Exact integer helpers for the FR arithmetic (fr-lines.md §2): C++ `/` truncates toward zero,
// the spec needs true floor and ceiling for negative numerators too.
#pragma once
#include <cstdint>

namespace drc {

/// floor(a / b) for b > 0, any sign of a.
constexpr std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

/// ceil(a / b) for b > 0, any sign of a.
constexpr std::int64_t ceil_div(std::int64_t a, std::int64_t b) {
  std::int64_t q = a / b;
  return (a % b != 0 && a > 0) ? q + 1 : q;
}

/// a mod b in [0, b) for b > 0.
constexpr std::int64_t floor_mod(std::int64_t a, std::int64_t b) {
  std::int64_t r = a % b;
  return r < 0 ? r + b : r;
}

}  // namespace drc
