// What `drc run` may do to the file at its output path: it owns only its own results. The file is
// locked against a second run on the same output (an advisory flock on ".NAME.lock" beside it,
// held for the whole run: the second run is refused at once), and whatever is there is read
// before anything is written: this experiment's results are resumed; anything else (a file that
// is not JSON, truncated results, JSON that is not a results file, another experiment's results)
// is refused with its path, and --force named, rather than overwritten.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace drc {

/// The run's exclusive hold on its output. Throws ConfigError("/output", ...) when another
/// process holds it or the lock file cannot be made.
class OutputLock {
 public:
  explicit OutputLock(const std::string& output);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;
  const std::string& lock_path() const { return lock_path_; }

 private:
  std::string lock_path_;
  int fd_ = -1;
};

/// The lock file of an output: ".NAME.lock" beside it (".drc-HASH.lock" for a name too long).
std::string output_lock_path(const std::string& output);

/// Checks what is at `output` before drc run touches it: nothing, or (unless `force`, which
/// replaces whatever is there) this experiment's results, which resume then reads
/// (harness/experiment/resume.hpp). Throws ConfigError("/output", ...) naming the file, what it
/// holds and --force otherwise.
void read_own_results(const std::string& output, const std::string& experiment, bool force);

}  // namespace drc
