// The one atomic writer (harness/io/atomic_file.hpp): a failed write never costs the old file,
// leaves no temporary, and names the path and the reason; only regular files are replaced; an
// input of the command is never overwritten; an OutputSet writes all of its files or none.
#include "harness/io/atomic_file.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace drc {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           fmt::format("drc_atomic_test_{}_{}", getpid(),
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    clear_inputs();
  }
  void TearDown() override {
    clear_inputs();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static void put(const std::string& p, const std::string& s) {
    std::ofstream(p, std::ios::binary) << s;
  }
  // Names in the directory other than `keep`: temporaries left behind would show here.
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), {}));
  }
  static std::string error_of(const std::function<void()>& f) {
    try {
      f();
    } catch (const WriteError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesANewFileWithTheUsualModeAndNoTemporary) {
  write_file_atomic(file("a.txt"), "hello\n");
  EXPECT_EQ(slurp(file("a.txt")), "hello\n");
  EXPECT_EQ(entries(), 1u);
  const mode_t mask = ::umask(0);
  ::umask(mask);
  EXPECT_EQ(fs::status(file("a.txt")).permissions(),
            static_cast<fs::perms>(0666 & ~mask) & fs::perms::mask);
}

TEST_F(AtomicFileTest, ReplacesARegularFileKeepingItsMode) {
  put(file("a.txt"), "old");
  fs::permissions(file("a.txt"), fs::perms::owner_read | fs::perms::owner_write);
  write_file_atomic(file("a.txt"), "new");
  EXPECT_EQ(slurp(file("a.txt")), "new");
  EXPECT_EQ(fs::status(file("a.txt")).permissions() & fs::perms::mask,
            fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFileTest, AFailedWriteKeepsTheOldFileAndRemovesTheTemporary) {
  put(file("a.txt"), "precious");
  // A file-size limit makes write() fail with EFBIG, as a full disk fails it with ENOSPC.
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  ::getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 1000;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string err =
      error_of([&] { write_file_atomic(file("a.txt"), std::string(5000, 'x')); });
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, SIG_DFL);
  EXPECT_NE(err.find("cannot write '" + file("a.txt") + "'"), std::string::npos) << err;
  EXPECT_NE(err.find("too large"), std::string::npos) << err;  // strerror(EFBIG)
  EXPECT_EQ(slurp(file("a.txt")), "precious");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFileTest, AMissingDirectoryIsNamedAndNothingIsCreated) {
  const std::string err = error_of([&] { write_file_atomic(file("no/x.json"), "{}"); });
  EXPECT_NE(err.find("No such file or directory"), std::string::npos) << err;
  EXPECT_EQ(entries(), 0u);
}

TEST_F(AtomicFileTest, RefusesToReplaceAnythingButARegularFile) {
  fs::create_directory(file("d"));
  ASSERT_EQ(::mkfifo(file("fifo").c_str(), 0600), 0);
  fs::create_symlink(file("target"), file("link"));
  put(file("target"), "t");
  EXPECT_NE(error_of([&] { write_file_atomic(file("d"), "x"); }).find("a directory"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_file_atomic(file("fifo"), "x"); }).find("a FIFO"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_file_atomic(file("link"), "x"); }).find("a symbolic link"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_file_atomic("/dev/null", "x"); }).find("a character device"),
            std::string::npos);
  struct stat st {};
  ASSERT_EQ(::lstat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_TRUE(fs::is_fifo(file("fifo")));
  EXPECT_TRUE(fs::is_symlink(file("link")));
  EXPECT_EQ(slurp(file("target")), "t");
  EXPECT_EQ(entries(), 4u);
}

TEST_F(AtomicFileTest, RefusesToWriteOverAnInputByAnyName) {
  put(file("in.raw"), "voxels");
  fs::create_hard_link(file("in.raw"), file("alias.raw"));
  register_input(file("in.raw"));
  EXPECT_NE(error_of([&] { write_file_atomic(file("in.raw"), "x"); }).find("an input"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_file_atomic(file("alias.raw"), "x"); }).find("an input"),
            std::string::npos);
  EXPECT_EQ(slurp(file("in.raw")), "voxels");
  clear_inputs();
  write_file_atomic(file("alias.raw"), "x");
  EXPECT_EQ(slurp(file("in.raw")), "voxels");  // the rename replaced the name, not the file
}

TEST_F(AtomicFileTest, ALongNameStillGetsATemporary) {
  const std::string name = std::string(252, 'n');
  write_file_atomic(file(name), "ok");
  EXPECT_EQ(slurp(file(name)), "ok");
}

TEST_F(AtomicFileTest, AnUncommittedFileLeavesNothing) {
  put(file("a.txt"), "old");
  {
    AtomicFile f(file("a.txt"));
    f.write("partial");
  }
  EXPECT_EQ(slurp(file("a.txt")), "old");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFileTest, AnOutputSetWritesAllOrNone) {
  put(file("a.png"), "old a");
  {
    OutputSet set;
    set.add(file("a.png"), "new a");
    EXPECT_THROW(set.add(file("nodir/b.json"), "b"), WriteError);
  }
  EXPECT_EQ(slurp(file("a.png")), "old a");
  EXPECT_EQ(entries(), 1u);

  // A rename that fails after the first one succeeded: the first target gets its old file back.
  put(file("b.json"), "old b");
  {
    OutputSet set;
    set.add(file("a.png"), "new a");
    set.add(file("c.txt"), "new c");
    set.add(file("b.json"), "new b");
    fs::remove(file("b.json"));
    fs::create_directory(file("b.json"));  // the target changed kind before the commit
    EXPECT_THROW(set.commit(), WriteError);
  }
  EXPECT_EQ(slurp(file("a.png")), "old a");
  EXPECT_FALSE(fs::exists(file("c.txt")));
  EXPECT_TRUE(fs::is_directory(file("b.json")));
  EXPECT_EQ(entries(), 2u);

  fs::remove(file("b.json"));
  OutputSet set;
  set.add(file("a.png"), "new a");
  set.add(file("b.json"), "new b");
  set.commit();
  EXPECT_EQ(slurp(file("a.png")), "new a");
  EXPECT_EQ(slurp(file("b.json")), "new b");
  EXPECT_EQ(entries(), 2u);
}

TEST_F(AtomicFileTest, AnOutputNamedTwiceIsRefused) {
  EXPECT_NE(error_of([&] {
              check_outputs({file("a"), file("b"), dir_.string() + "/./a"});
            }).find("named twice"),
            std::string::npos);
  OutputSet set;
  set.add(file("a"), "1");
  EXPECT_THROW(set.add(file("a"), "2"), WriteError);
}

}  // namespace
}  // namespace drc
