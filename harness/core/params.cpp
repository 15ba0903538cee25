#include "harness/core/params.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace drc {

const std::string* ParamReader::take(const std::string& name) {
  known_.push_back(name);
  const auto it = params_.find(name);
  return it == params_.end() ? nullptr : &it->second;
}

double ParamReader::real(const std::string& name, double fallback, double lo, double hi) {
  const std::string* v = take(name);
  if (!v) return fallback;
  double x = 0;
  const char* first = v->data();
  const char* last = v->data() + v->size();
  auto [ptr, ec] = std::from_chars(first, last, x);
  if (v->empty() || ec != std::errc() || ptr != last || !std::isfinite(x) || x < lo || x > hi) {
    throw std::invalid_argument(
        fmt::format("{}: parameter {}={} must be a number in [{}, {}]", owner_, name, *v, lo, hi));
  }
  return x;
}

std::int64_t ParamReader::integer(const std::string& name, std::int64_t fallback, std::int64_t lo,
                                  std::int64_t hi) {
  const std::string* v = take(name);
  if (!v) return fallback;
  std::int64_t x = 0;
  const char* first = v->data();
  const char* last = v->data() + v->size();
  auto [ptr, ec] = std::from_chars(first, last, x);
  if (v->empty() || ec != std::errc() || ptr != last || x < lo || x > hi) {
    throw std::invalid_argument(fmt::format("{}: parameter {}={} must be an integer in [{}, {}]",
                                            owner_, name, *v, lo, hi));
  }
  return x;
}

bool ParamReader::flag(const std::string& name, bool fallback) {
  const std::string* v = take(name);
  if (!v) return fallback;
  if (*v == "1" || *v == "true" || *v == "yes") return true;
  if (*v == "0" || *v == "false" || *v == "no") return false;
  throw std::invalid_argument(
      fmt::format("{}: parameter {}={} must be 0 or 1 (true/false)", owner_, name, *v));
}

std::string ParamReader::choice(const std::string& name, const std::string& fallback,
                                const std::vector<std::string>& allowed) {
  const std::string* v = take(name);
  if (!v) return fallback;
  if (std::find(allowed.begin(), allowed.end(), *v) == allowed.end()) {
    throw std::invalid_argument(fmt::format("{}: parameter {}={} must be one of {}", owner_, name,
                                            *v, fmt::join(allowed, ", ")));
  }
  return *v;
}

void ParamReader::finish() const {
  for (const auto& [name, value] : params_) {
    if (std::find(known_.begin(), known_.end(), name) == known_.end()) {
      throw std::invalid_argument(
          known_.empty() ? fmt::format("{} takes no parameters, got {}={}", owner_, name, value)
                         : fmt::format("{}: unknown parameter '{}'; known: {}", owner_, name,
                                       fmt::join(known_, ", ")));
    }
  }
}

}  // namespace drc
