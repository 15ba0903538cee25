#include "harness/experiment/output_guard.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>

#include "harness/io/json_reader.hpp"
#include "harness/io/load_common.hpp"

namespace drc {

std::string output_lock_path(const std::string& output) {
  const std::filesystem::path p(output);
  const std::string name = p.filename().string();
  std::string lock = "." + name + ".lock";
  if (lock.size() > 255) lock = fmt::format(".drc-{:016x}.lock", std::hash<std::string>{}(name));
  return (p.parent_path() / lock).string();
}

OutputLock::OutputLock(const std::string& output) : lock_path_(output_lock_path(output)) {
  fd_ = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd_ < 0) {
    throw ConfigError("/output", fmt::format("cannot make the lock file '{}' of '{}': {}",
                                             lock_path_, output, std::strerror(errno)));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw ConfigError("/output",
                        fmt::format("'{}' is in use: another drc run on it is running now (it "
                                    "holds '{}'); wait for it or stop it",
                                    output, lock_path_));
    }
    throw ConfigError("/output",
                      fmt::format("cannot lock '{}': {}", lock_path_, std::strerror(err)));
  }
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock; the file stays (removing it would race)
}

void read_own_results(const std::string& output, const std::string& experiment, bool force) {
  struct stat st {};
  if (::lstat(output.c_str(), &st) != 0) return;  // nothing there yet
  if (force) return;  // the writer refuses a non-regular file on its own
  auto refuse = [&](const std::string& what) {
    throw ConfigError("/output",
                      fmt::format("'{}' {}; drc run replaces only its own results: move it away, "
                                  "or pass --force to replace it",
                                  output, what));
  };
  if (!S_ISREG(st.st_mode)) refuse("is not a regular file");
  std::string text;
  try {
    text = read_file_text(output, kMaxJsonFileBytes, /*is_input=*/false);
  } catch (const std::exception& e) {
    refuse(fmt::format("cannot be read ({})", e.what()));
  }
  nlohmann::json doc;
  try {
    doc = parse_json_strict(text);
  } catch (const ConfigError& e) {
    refuse(text.empty()
               ? "is empty"
               : fmt::format("is not valid JSON (truncated or not results?): {}", e.what()));
  }
  if (!doc.is_object() || !doc.contains("schema_version") || !doc.contains("experiment") ||
      !doc.contains("cases") || !doc["cases"].is_array()) {
    refuse("is JSON but not a drc results file");
  }
  if (!doc["experiment"].is_string() || doc["experiment"].get<std::string>() != experiment) {
    refuse(fmt::format("holds the results of experiment {}, not '{}'", doc["experiment"].dump(),
                       experiment));
  }
  for (const auto& rec : doc["cases"]) {
    if (!rec.is_object() || !rec.contains("id") || !rec["id"].is_string()) {
      refuse("holds a case record without a string id");
    }
  }
}

}  // namespace drc
