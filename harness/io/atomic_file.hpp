// The one way drc writes a file. Every output (images, depth maps, JSON records, results, raw
// volumes, reports) goes to a unique temporary file (mkstemp: ".NAME.tmp-XXXXXX") in the target's
// own directory; every
// write, the fsync and the close are checked; only then is the temporary renamed over the target.
// On any failure the temporary is removed, the old file is untouched, and a WriteError names the
// path and the system's reason ("cannot write 'o.png': No space left on device").
//
// The writer refuses to replace anything but a regular file (a device node, FIFO, directory or
// symbolic link at the target is refused, never swapped for a file) and refuses to write over a
// file this command reads (register_input: the volume, the config, files a config names), however
// it is named (device and inode are compared).
//
// A command with several outputs stages them in an OutputSet and commits them together: every
// file is written and synced before the first rename, so a failure leaves all targets as they
// were.
#pragma once
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace drc {

/// Any failure to write an output; the message names the path and the reason.
struct WriteError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Records `path` (when it exists) as an input of this command: no output may replace it.
void register_input(const std::string& path);
/// Forgets every registered input (tests; a long-lived process between commands).
void clear_inputs();

/// Throws WriteError unless `path` may be written: it is absent or a regular file, it is not a
/// registered input, and its directory exists. Commands call it for every output before any work;
/// AtomicFile calls it again when it opens the temporary.
void check_output_path(const std::string& path);

/// check_output_path for each non-empty path, and no two of them naming the same file: what a
/// command calls before its work (its OutputSet repeats the checks when it writes).
void check_outputs(const std::vector<std::string>& paths);

/// One output file in progress. Destroying it before commit() removes the temporary.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t n);
  void write(std::string_view text) { write(text.data(), text.size()); }
  /// fsync and close the temporary (both checked). Idempotent; commit() calls it.
  void finish();
  /// finish(), then rename the temporary over the target and sync the directory.
  void commit();

  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return tmp_; }

 private:
  friend class OutputSet;
  [[noreturn]] void fail(const std::string& what, int err);
  void discard() noexcept;

  std::string path_, tmp_;
  int fd_ = -1;
  bool finished_ = false, committed_ = false;
};

/// The outputs of one command, written all or none. add() checks the path at once (so a command
/// can stage every output before its work); commit() finishes every file, then renames them in
/// order. Should a rename fail, the targets already replaced get their previous contents back
/// (kept through a hard link made just before) and the new ones are removed.
class OutputSet {
 public:
  OutputSet() = default;
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  /// Checks the path (and that no other output of the set names the same file), creates the
  /// temporary, and returns it for writing. An empty path is ignored and returns nullptr.
  AtomicFile* add(const std::string& path);
  /// add(path)->write(bytes) for a non-empty path.
  void add(const std::string& path, std::string_view bytes);
  void commit();

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
};

/// Removes the temporaries a killed writer of `path` left (".NAME.tmp-XXXXXX" next to it). Only
/// for a caller that knows no other process writes `path` now (drc run, holding its lock).
/// Returns how many were removed.
std::size_t remove_stale_temporaries(const std::string& path);

/// Writes `bytes` to `path` through an AtomicFile.
void write_file_atomic(const std::string& path, std::string_view bytes);

}  // namespace drc
