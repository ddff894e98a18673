// lfsim::io's output layer: what each kind of path receives (a regular file is replaced by
// a rename, a device or FIFO is written in place, a symbolic link leads to its target),
// what is refused, and that a failed or abandoned output leaves no temporary. Special
// files are made in a scratch folder, never on /dev.
#include "lfsim/io/atomic_file.hpp"
#include "lfsim/io/temporaries.hpp"
#include "lfsim/test/files.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <system_error>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace io = lfsim::io;
using lfsim::test::read_text;
using lfsim::test::ScratchDir;
using lfsim::test::write_text;

// Everything in `dir` other than the names given: the temporaries an output left.
std::vector<std::string> others(const fs::path& dir, const std::set<std::string>& expected) {
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir))
    if (!expected.count(e.path().filename().string())) left.push_back(e.path().filename().string());
  return left;
}

// A character device with /dev/null's (1, 3) or /dev/full's (1, 7) numbers; false when
// this process may not make one (not root).
bool make_char_device(const fs::path& p, unsigned minor) {
  return ::mknod(p.c_str(), S_IFCHR | 0600, makedev(1, minor)) == 0;
}

bool is_char_device(const fs::path& p) {
  struct stat st;
  return ::lstat(p.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

TEST(AtomicFile, AbsentFileIsCreatedAndNoTemporaryStays) {
  ScratchDir dir;
  io::write_file_atomic(dir / "a.txt", "hello\n");
  EXPECT_EQ(read_text(dir / "a.txt"), "hello\n");
  EXPECT_TRUE(others(dir.path(), {"a.txt"}).empty());
}

TEST(AtomicFile, RegularFileIsReplacedByARename) {
  ScratchDir dir;
  write_text(dir / "a.txt", "old contents, longer than the new\n");
  struct stat before, after;
  ASSERT_EQ(::stat((dir / "a.txt").c_str(), &before), 0);
  io::write_file_atomic(dir / "a.txt", "new\n");
  ASSERT_EQ(::stat((dir / "a.txt").c_str(), &after), 0);
  EXPECT_EQ(read_text(dir / "a.txt"), "new\n");
  EXPECT_NE(before.st_ino, after.st_ino) << "written in place, not renamed over";
}

TEST(AtomicFile, CharacterDeviceIsWrittenInPlaceAndStaysADevice) {
  ScratchDir dir;
  if (!make_char_device(dir / "null", 3)) GTEST_SKIP() << "mknod needs root: " << std::strerror(errno);
  EXPECT_EQ(io::resolve_output(dir / "null").kind, io::OutputKind::stream);
  io::write_file_atomic(dir / "null", std::string(100000, 'x'));
  EXPECT_TRUE(is_char_device(dir / "null"));
  EXPECT_TRUE(others(dir.path(), {"null"}).empty());
}

TEST(AtomicFile, FullDeviceFailsWithNoSpaceAndStaysADevice) {
  ScratchDir dir;
  if (!make_char_device(dir / "full", 7)) GTEST_SKIP() << "mknod needs root: " << std::strerror(errno);
  try {
    io::write_file_atomic(dir / "full", "x");
    ADD_FAILURE() << "a write to a full device succeeded";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code(), std::errc::no_space_on_device);
    EXPECT_NE(std::string(e.what()).find((dir / "full").string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(is_char_device(dir / "full"));
}

TEST(AtomicFile, FifoReceivesTheBytesAndStaysAFifo) {
  ScratchDir dir;
  const fs::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  // Held open for reading and writing, the FIFO has a reader: the writer's open does not block.
  const int fd = ::open(fifo.c_str(), O_RDWR | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  io::write_file_atomic(fifo, "through the pipe\n");
  char buf[64] = {};
  const ssize_t n = ::read(fd, buf, sizeof buf);
  ::close(fd);
  EXPECT_EQ(std::string(buf, n > 0 ? static_cast<std::size_t>(n) : 0), "through the pipe\n");
  struct stat st;
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST(AtomicFile, SymlinkStaysALinkAndItsTargetGetsTheBytes) {
  ScratchDir dir;
  fs::create_directories(dir / "sub");
  write_text(dir / "sub/target.txt", "old\n");
  fs::create_symlink("sub/target.txt", dir / "link");  // relative to the link's folder
  io::write_file_atomic(dir / "link", "new\n");
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(read_text(dir / "sub/target.txt"), "new\n");
  // The temporary was made beside the target (a rename never crosses folders).
  EXPECT_TRUE(others(dir / "sub", {"target.txt"}).empty());
  EXPECT_TRUE(others(dir.path(), {"sub", "link"}).empty());
}

TEST(AtomicFile, DanglingSymlinkCreatesItsTarget) {
  ScratchDir dir;
  fs::create_directories(dir / "sub");
  fs::create_symlink("sub/new.txt", dir / "link");
  EXPECT_EQ(io::resolve_output(dir / "link").path, dir / "sub/new.txt");
  io::write_file_atomic(dir / "link", "made\n");
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(read_text(dir / "sub/new.txt"), "made\n");
}

TEST(AtomicFile, SymlinkToADeviceWritesTheDevice) {
  ScratchDir dir;
  if (!make_char_device(dir / "null", 3)) GTEST_SKIP() << "mknod needs root: " << std::strerror(errno);
  fs::create_symlink("null", dir / "link");
  io::write_file_atomic(dir / "link", "x");
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_TRUE(is_char_device(dir / "null"));
}

TEST(AtomicFile, RefusedKindsSayWhatTheyAre) {
  ScratchDir dir;
  fs::create_directories(dir / "d");
  write_text(dir / "file", "x");
  fs::create_symlink("loop", dir / "loop");
  const struct {
    std::string path;
    std::string problem;
  } cases[] = {
      {(dir / "d").string(), "is a directory"},
      {(dir / "nodir/x").string(), "no such directory: '" + (dir / "nodir").string() + "'"},
      {(dir / "file/x").string(), "'" + (dir / "file").string() + "' is not a directory"},
      {(dir / "file/sub/x").string(), "'" + (dir / "file").string() + "' is not a directory"},
      {(dir / "loop").string(), "too many levels of symbolic links"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.path);
    const io::OutputTarget t = io::resolve_output(c.path);
    EXPECT_EQ(t.kind, io::OutputKind::refused);
    EXPECT_NE(t.problem.find(c.problem), std::string::npos) << t.problem;
    EXPECT_THROW(io::write_file_atomic(c.path, "x"), std::system_error);
  }
  EXPECT_TRUE(fs::is_directory(dir / "d"));
  EXPECT_EQ(read_text(dir / "file"), "x");
}

TEST(AtomicFile, SocketIsRefused) {
  ScratchDir dir;
  const fs::path p = dir / "sock";
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(p.string().size(), sizeof addr.sun_path);
  std::strcpy(addr.sun_path, p.c_str());
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(s, 0);
  ASSERT_EQ(::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0) << std::strerror(errno);
  const io::OutputTarget t = io::resolve_output(p);
  EXPECT_EQ(t.kind, io::OutputKind::refused);
  EXPECT_NE(t.problem.find("is a socket"), std::string::npos) << t.problem;
  EXPECT_THROW(io::write_file_atomic(p, "x"), std::system_error);
  struct stat st;
  EXPECT_TRUE(::lstat(p.c_str(), &st) == 0 && S_ISSOCK(st.st_mode));
  ::close(s);
}

TEST(StagedFile, UncommittedLeavesNeitherOutputNorTemporary) {
  ScratchDir dir;
  write_text(dir / "keep.txt", "before\n");
  {
    io::StagedFile a(dir / "a.txt", "a");
    io::StagedFile keep(dir / "keep.txt", "after\n");
    io::StagedFile fixed(dir / "b.txt", "b", {.tmp = dir / "b.txt.tmp", .fsync = false});
    EXPECT_TRUE(fs::exists(dir / "b.txt.tmp"));
  }
  EXPECT_EQ(read_text(dir / "keep.txt"), "before\n");
  EXPECT_TRUE(others(dir.path(), {"keep.txt"}).empty());
}

TEST(StagedFile, CommitMakesTheOutputVisible) {
  ScratchDir dir;
  io::StagedFile a(dir / "a.txt", "a\n");
  EXPECT_FALSE(fs::exists(dir / "a.txt"));
  a.commit();
  EXPECT_EQ(read_text(dir / "a.txt"), "a\n");
  EXPECT_TRUE(others(dir.path(), {"a.txt"}).empty());
}

TEST(StagedFile, FailedTemporaryWriteLeavesNothing) {
  ScratchDir dir;
  if (!make_char_device(dir / "full", 7)) GTEST_SKIP() << "mknod needs root: " << std::strerror(errno);
  // The temporary named here is the full device: its write fails, and the staged file
  // deletes what it names (a device made for this test, in the scratch folder).
  EXPECT_THROW(io::StagedFile(dir / "out.txt", "x", {.tmp = dir / "full", .fsync = false}), std::system_error);
  EXPECT_FALSE(fs::exists(dir / "out.txt"));
  EXPECT_FALSE(fs::exists(dir / "full"));
}

TEST(Temporaries, ListedTemporariesAreDeletedAndCommittedFilesAreNot) {
  ScratchDir dir;
  io::write_file_atomic(dir / "done.txt", "done\n");
  io::StagedFile pending(dir / "pending.txt", "pending\n");
  io::TemporaryRegistration part(dir / "x.part");
  write_text(dir / "x.part", "partial");
  ASSERT_EQ(others(dir.path(), {"done.txt"}).size(), 2u);
  io::remove_listed_temporaries();
  EXPECT_TRUE(others(dir.path(), {"done.txt"}).empty());
  EXPECT_EQ(read_text(dir / "done.txt"), "done\n");
}

TEST(Temporaries, ReleasedPathIsNoLongerListed) {
  ScratchDir dir;
  write_text(dir / "kept", "x");
  io::TemporaryRegistration r(dir / "kept");
  r.release();
  io::remove_listed_temporaries();
  EXPECT_TRUE(fs::exists(dir / "kept"));
}

}  // namespace
