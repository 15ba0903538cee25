#include "harness/io/json_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "harness/io/load_common.hpp"

namespace drc {

using nlohmann::json;

namespace {

// Where the parser is, for messages: one frame per open object or array.
struct Frame {
  bool object = false;
  std::set<std::string> keys;
  std::string key;
  std::size_t index = 0;
};

std::string pointer(const std::vector<Frame>& stack, std::size_t depth) {
  std::string p;
  for (std::size_t i = 0; i < depth && i < stack.size(); ++i) {
    p += "/" + (stack[i].object ? stack[i].key : std::to_string(stack[i].index));
  }
  return p.empty() ? "/" : p;
}

}  // namespace

json parse_json_strict(std::string_view text) {
  std::vector<Frame> stack;
  auto element_done = [&] {
    if (!stack.empty() && !stack.back().object) ++stack.back().index;
  };
  const json::parser_callback_t cb = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        stack.push_back(Frame{event == json::parse_event_t::object_start, {}, {}, 0});
        break;
      case json::parse_event_t::key: {
        Frame& f = stack.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) {
          throw ConfigError(pointer(stack, stack.size()), "key given twice in one object");
        }
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        stack.pop_back();
        element_done();
        break;
      case json::parse_event_t::value:
        element_done();
        break;
    }
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), cb);
  } catch (const json::parse_error& e) {
    throw ConfigError("/", fmt::format("not valid JSON: {}", e.what()));
  }
}

json read_json_file(const std::string& path) {
  std::string text;
  try {
    text = read_file_text(path, kMaxJsonFileBytes);
  } catch (const std::runtime_error& e) {
    throw ConfigError(path, e.what());
  }
  try {
    return parse_json_strict(text);
  } catch (const ConfigError& e) {
    if (e.path() == "/") throw ConfigError(path, std::string(e.what()).substr(3));
    throw ConfigError(e.path(),
                      std::string(e.what()).substr(e.path().size() + 2) + " (in " + path + ")");
  }
}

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
