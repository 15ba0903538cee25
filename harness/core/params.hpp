// Named parameters (`--param name=value`) of a generator or a loader, read with checked types and
// ranges; a name nothing read is an error.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace drc {

/// Named parameters of a generator or loader (`--param name=value`), read with checked types and
/// ranges. finish() refuses any name nothing read: a misspelt parameter is an error, not a no-op.
class ParamReader {
 public:
  ParamReader(const std::map<std::string, std::string>& params, std::string owner)
      : params_(params), owner_(std::move(owner)) {}
  double real(const std::string& name, double fallback, double lo, double hi);
  std::int64_t integer(const std::string& name, std::int64_t fallback, std::int64_t lo,
                       std::int64_t hi);
  bool flag(const std::string& name, bool fallback);
  std::string choice(const std::string& name, const std::string& fallback,
                     const std::vector<std::string>& allowed);
  bool has(const std::string& name) const { return params_.count(name) > 0; }
  void finish() const;

 private:
  const std::string* take(const std::string& name);
  const std::map<std::string, std::string>& params_;
  std::string owner_;
  std::vector<std::string> known_;
};

}  // namespace drc
