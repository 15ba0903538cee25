// A strict reader of JSON configs: every key of an object must be read, or finish() throws a
// ConfigError naming its JSON path; typed getters refuse a wrong type with the path and the
// value. Shared by the experiment configs (harness/config) and the hard cases
// (harness/hard_cases).
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

namespace drc {

/// A config error: the message starts with the JSON path of the offending value.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& path, const std::string& what)
      : std::runtime_error(path + ": " + what), path_(path) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Parses JSON text strictly: a syntax error, or a key given twice in one object (which
/// nlohmann's parser would silently resolve to the last value), throws ConfigError at the JSON
/// path where it is ("/cases/3/kernel: key given twice").
nlohmann::json parse_json_strict(std::string_view text);

/// Results files, configs and shards are text this size at most (a 10^5-case sweep takes ~100 MB).
inline constexpr std::uint64_t kMaxJsonFileBytes = std::uint64_t{1} << 30;

/// Reads and parses a JSON file: a regular file (a FIFO or device is refused without blocking),
/// recorded as an input of this command (no output may replace it), at most kMaxJsonFileBytes.
/// Errors are ConfigError whose path is the file for I/O and syntax, the JSON path for a
/// duplicate key, each message naming the file.
nlohmann::json read_json_file(const std::string& path);

/// Reads an object's keys, remembering which were read; finish() reports the rest.
class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string path);
  bool has(const std::string& key) const { return j_.contains(key); }
  /// The value of a key (ConfigError "required" if absent); marks it read.
  const nlohmann::json& at(const std::string& key);
  std::string path(const std::string& key) const { return path_ + "/" + key; }
  /// Throws ConfigError at the first key nothing read.
  void finish() const;

 private:
  const nlohmann::json& j_;
  std::string path_;
  std::set<std::string> used_;
};

std::string get_string(const nlohmann::json& v, const std::string& path);
bool get_bool(const nlohmann::json& v, const std::string& path);
/// An integer in the int64 range.
std::int64_t get_int(const nlohmann::json& v, const std::string& path);
/// A finite number.
double get_number(const nlohmann::json& v, const std::string& path);

}  // namespace drc
