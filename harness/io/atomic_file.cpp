#include "harness/io/atomic_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <utility>

namespace drc {

namespace {

struct FileId {
  dev_t dev;
  ino_t ino;
  std::string path;
};

std::mutex& inputs_mutex() {
  static std::mutex m;
  return m;
}
std::vector<FileId>& inputs() {
  static std::vector<FileId> v;
  return v;
}

std::string directory_of(const std::string& path) {
  const std::filesystem::path p(path);
  const std::string dir = p.parent_path().string();
  return dir.empty() ? std::string(".") : dir;
}

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  if (S_ISLNK(m)) return "a symbolic link";
  return "not a regular file";
}

// The mode a new file gets: 0666 less the umask (mkstemp makes 0600).
mode_t new_file_mode() {
  static const mode_t mode = [] {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    return static_cast<mode_t>(0666 & ~mask);
  }();
  return mode;
}

void sync_directory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);  // best effort: the rename is done; some file systems refuse fsync on directories
  ::close(fd);
}

// The temporary's name: ".NAME.TAG-XXXXXX" next to the target, or ".drc-TAG-XXXXXX" when that
// would pass NAME_MAX (so a name of 255 characters still gets a temporary).
std::string temp_template(const std::string& path, const char* tag) {
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string mine = "." + name + "." + tag + "-XXXXXX";
  return directory_of(path) + "/" +
         (mine.size() <= 255 ? mine : std::string(".drc-") + tag + "-XXXXXX");
}

// A name next to `path` that does not exist yet, made by mkstemp (O_EXCL: never a symlink's
// target) and kept open.
std::string make_temp(const std::string& path, const char* tag, int& fd) {
  std::string tmpl = temp_template(path, tag);
  fd = ::mkostemp(tmpl.data(), O_CLOEXEC);
  return tmpl;
}

}  // namespace

void register_input(const std::string& path) {
  struct stat st {};
  if (path.empty() || ::stat(path.c_str(), &st) != 0) return;
  std::lock_guard lock(inputs_mutex());
  for (const FileId& f : inputs()) {
    if (f.dev == st.st_dev && f.ino == st.st_ino) return;
  }
  inputs().push_back({st.st_dev, st.st_ino, path});
}

void clear_inputs() {
  std::lock_guard lock(inputs_mutex());
  inputs().clear();
}

void check_output_path(const std::string& path) {
  if (path.empty()) throw WriteError("cannot write '': empty output path");
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode)) {
      throw WriteError(fmt::format("cannot write '{}': it is {}; drc replaces only regular files",
                                   path, kind_of(st.st_mode)));
    }
    std::lock_guard lock(inputs_mutex());
    for (const FileId& f : inputs()) {
      if (f.dev == st.st_dev && f.ino == st.st_ino) {
        throw WriteError(
            f.path == path ? fmt::format("cannot write '{}': it is an input of this command", path)
                           : fmt::format("cannot write '{}': it is an input of this command ('{}')",
                                         path, f.path));
      }
    }
  } else if (errno != ENOENT) {
    throw WriteError(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
  }
  const std::string dir = directory_of(path);
  struct stat ds {};
  if (::stat(dir.c_str(), &ds) != 0) {
    throw WriteError(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
  }
  if (!S_ISDIR(ds.st_mode)) {
    throw WriteError(fmt::format("cannot write '{}': '{}' is not a directory", path, dir));
  }
}

namespace {

bool same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ea, eb;
  const fs::path pa = fs::weakly_canonical(fs::absolute(a, ea), ea);
  const fs::path pb = fs::weakly_canonical(fs::absolute(b, eb), eb);
  return !ea && !eb && pa == pb;
}

}  // namespace

void check_outputs(const std::vector<std::string>& paths) {
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (paths[i].empty()) continue;
    check_output_path(paths[i]);
    for (std::size_t j = 0; j < i; ++j) {
      if (!paths[j].empty() && same_file(paths[i], paths[j])) {
        throw WriteError(
            fmt::format("cannot write '{}': it is named twice as an output", paths[i]));
      }
    }
  }
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  check_output_path(path_);
  tmp_ = make_temp(path_, "tmp", fd_);
  if (fd_ < 0) {
    const int err = errno;
    tmp_.clear();
    fail("", err);
  }
  // Keep the mode of the file replaced, else the mode a new file would get.
  struct stat st {};
  const mode_t mode = ::stat(path_.c_str(), &st) == 0 ? (st.st_mode & 07777) : new_file_mode();
  if (::fchmod(fd_, mode) != 0) fail("", errno);
}

AtomicFile::~AtomicFile() {
  if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (!tmp_.empty() && !committed_) {
    ::unlink(tmp_.c_str());
    tmp_.clear();
  }
}

void AtomicFile::fail(const std::string& what, int err) {
  discard();
  throw WriteError(fmt::format("cannot write '{}': {}{}", path_, what, std::strerror(err)));
}

void AtomicFile::write(const void* data, std::size_t n) {
  if (fd_ < 0 || finished_) {
    throw WriteError(fmt::format("cannot write '{}': the file is already closed", path_));
  }
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      fail("", errno);
    }
    if (w == 0) fail("", ENOSPC);
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void AtomicFile::finish() {
  if (finished_) return;
  if (fd_ < 0) throw WriteError(fmt::format("cannot write '{}': the file is closed", path_));
  if (::fsync(fd_) != 0) fail("", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("", errno);
  finished_ = true;
}

void AtomicFile::commit() {
  if (committed_) return;
  finish();
  // The target may have changed kind since the check (a device node made meanwhile).
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    discard();
    throw WriteError(fmt::format("cannot write '{}': it is {}; drc replaces only regular files",
                                 path_, kind_of(st.st_mode)));
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail("", errno);
  committed_ = true;
  tmp_.clear();
  sync_directory(directory_of(path_));
}

OutputSet::~OutputSet() = default;

AtomicFile* OutputSet::add(const std::string& path) {
  if (path.empty()) return nullptr;
  for (const auto& f : files_) {
    if (same_file(path, f->path())) {
      throw WriteError(fmt::format("cannot write '{}': it is named twice as an output", path));
    }
  }
  files_.push_back(std::make_unique<AtomicFile>(path));
  return files_.back().get();
}

void OutputSet::add(const std::string& path, std::string_view bytes) {
  if (AtomicFile* f = add(path)) f->write(bytes);
}

void OutputSet::commit() {
  for (auto& f : files_) f->finish();
  // Hard links to the files about to be replaced, so a failed rename can put them back.
  std::vector<std::string> backups(files_.size());
  std::vector<bool> existed(files_.size(), false);
  struct Cleanup {
    std::vector<std::string>& names;
    ~Cleanup() {
      for (const std::string& b : names) {
        if (!b.empty()) ::unlink(b.c_str());
      }
    }
  } cleanup{backups};
  if (files_.size() > 1) {
    for (std::size_t i = 0; i < files_.size(); ++i) {
      struct stat st {};
      if (::lstat(files_[i]->path().c_str(), &st) != 0) continue;
      existed[i] = true;
      int fd = -1;
      std::string name = make_temp(files_[i]->path(), "old", fd);
      if (fd < 0) continue;
      ::close(fd);
      ::unlink(name.c_str());
      if (::link(files_[i]->path().c_str(), name.c_str()) == 0) backups[i] = name;
    }
  }
  for (std::size_t i = 0; i < files_.size(); ++i) {
    try {
      files_[i]->commit();
    } catch (...) {
      for (std::size_t j = 0; j < i; ++j) {
        const std::string& target = files_[j]->path();
        if (!backups[j].empty()) {
          if (::rename(backups[j].c_str(), target.c_str()) == 0) backups[j].clear();
        } else if (!existed[j]) {
          ::unlink(target.c_str());
        }  // else: no link could be made (a file system without them); the new file stays
      }
      throw;
    }
  }
}

std::size_t remove_stale_temporaries(const std::string& path) {
  const std::string tmpl = temp_template(path, "tmp");
  const std::string prefix = std::filesystem::path(tmpl).filename().string();
  const std::string stem = prefix.substr(0, prefix.size() - 6);
  if (stem.rfind(".drc-", 0) == 0) return 0;  // the shared short name: not ours to remove
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(directory_of(path), ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() == stem.size() + 6 && n.compare(0, stem.size(), stem) == 0 &&
        e.is_regular_file(ec) && ::unlink(e.path().c_str()) == 0) {
      ++removed;
    }
  }
  return removed;
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  AtomicFile f(path);
  f.write(bytes);
  f.commit();
}

}  // namespace drc
