// Every file drc writes goes through a temporary file and a rename (README: "every file drc writes
// goes through a temporary file and a rename"), so a write that fails midway leaves the old file
// as it was. Each writer runs in a child process whose file-size limit (RLIMIT_FSIZE, SIGXFSZ
// ignored: writes past it fail with EFBIG) stops it after 4 KiB of a much longer output; the
// parent checks that the writer reported the failure and that the old file is byte for byte
// intact. A writer that wrote straight to its target would have truncated it.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>

#include "harness/core/volume.hpp"
#include "harness/io/image_io.hpp"
#include "harness/io/load_raw.hpp"

namespace drc {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class AtomicWrite : public ::testing::Test {
 protected:
  AtomicWrite() {
    char tmpl[] = "/tmp/drc_atomic_XXXXXX";
    dir_ = ::mkdtemp(tmpl);
  }
  ~AtomicWrite() override { fs::remove_all(dir_); }

  // Runs `write` in a child limited to `limit` bytes per file; returns its exit code: 0 the writer
  // threw (reported the failure), 1 it returned normally, 2 the child died otherwise.
  static int run_limited(const std::function<void()>& write, rlim_t limit) {
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid == 0) {
      std::signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{limit, limit};
      ::setrlimit(RLIMIT_FSIZE, &lim);
      int code = 1;
      try {
        write();
      } catch (const std::exception&) {
        code = 0;
      }
      ::_exit(code);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 2;
  }

  // The old file survives a failed write, and the failure is reported; then, unlimited, the same
  // write replaces the file.
  void expect_atomic(const std::string& name,
                     const std::function<void(const std::string&)>& write) {
    const std::string path = dir_ + "/" + name;
    const std::string old = "the old contents of " + name + ", which must survive\n";
    std::ofstream(path, std::ios::binary) << old;
    EXPECT_EQ(run_limited([&] { write(path); }, 4096), 0)
        << name << ": the writer did not report a failed write";
    EXPECT_EQ(slurp(path), old) << name << ": a failed write damaged the old file";
    EXPECT_EQ(run_limited([&] { write(path); }, RLIM_INFINITY), 1) << name;
    const std::string now = slurp(path);
    EXPECT_GT(now.size(), std::size_t{1} << 16) << name << ": the write did not replace the file";
  }

  std::string dir_;
};

TEST_F(AtomicWrite, PngSurvivesAFailedWrite) {
  Image8 image{512, 512, 1, std::vector<std::uint8_t>(512 * 512)};
  std::mt19937 rng(7);  // noise: no PNG filter compresses it below the file-size limit
  for (std::uint8_t& p : image.pixels) p = static_cast<std::uint8_t>(rng());
  expect_atomic("image.png", [&](const std::string& p) { write_png(p, image); });
}

TEST_F(AtomicWrite, PfmSurvivesAFailedWrite) {
  const std::vector<float> values(256 * 256, 0.5f);
  expect_atomic("depth.pfm", [&](const std::string& p) { write_pfm(p, 256, 256, values); });
}

TEST_F(AtomicWrite, TextSurvivesAFailedWrite) {
  const std::string text(1 << 18, 'x');
  expect_atomic("results.json", [&](const std::string& p) { write_text_atomic(p, text); });
}

TEST_F(AtomicWrite, RawVolumesSurviveAFailedWrite) {
  const Volume volume({64, 64, 64}, DType::u8);
  expect_atomic("convert_64x64x64_uint8.raw",
                [&](const std::string& p) { write_raw_file(volume, p, /*force=*/true); });
}

}  // namespace
}  // namespace drc
