#include "harness/io/json_reader.hpp"

#include <cmath>

namespace drc {

using nlohmann::json;

JsonObject::JsonObject(const json& j, std::string path) : j_(j), path_(std::move(path)) {
  if (!j_.is_object()) throw ConfigError(path_.empty() ? "/" : path_, "expected an object");
}

const json& JsonObject::at(const std::string& key) {
  if (!j_.contains(key)) throw ConfigError(path(key), "required");
  used_.insert(key);
  return j_.at(key);
}

void JsonObject::finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (!used_.count(it.key())) throw ConfigError(path(it.key()), "unknown key (nothing reads it)");
  }
}

std::string get_string(const json& v, const std::string& path) {
  if (!v.is_string())
    throw ConfigError(path, std::string("expected a string, got ") + v.type_name());
  return v.get<std::string>();
}

bool get_bool(const json& v, const std::string& path) {
  if (!v.is_boolean())
    throw ConfigError(path, std::string("expected true or false, got ") + v.type_name());
  return v.get<bool>();
}

std::int64_t get_int(const json& v, const std::string& path) {
  if (!v.is_number_integer()) throw ConfigError(path, "expected an integer, got " + v.dump());
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t{INT64_MAX}) {
    throw ConfigError(path, "integer out of the int64 range");
  }
  return v.get<std::int64_t>();
}

double get_number(const json& v, const std::string& path) {
  if (!v.is_number()) throw ConfigError(path, "expected a number, got " + v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw ConfigError(path, "expected a finite number");
  return d;
}

}  // namespace drc
