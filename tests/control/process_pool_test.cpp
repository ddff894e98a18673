// io::for_each_in_processes: every item once, in child processes; failures named by item.
#include "lfsim/io/process_pool.hpp"

#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <condition_variable>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Each item leaves a file holding the pid that made it: the only way a child's work
// reaches the parent.
void mark(const fs::path& dir, std::size_t i) {
  std::ofstream(dir / std::to_string(i), std::ios::app) << ::getpid() << "\n";
}

TEST(ProcessPool, RunsEveryItemOnceInChildProcesses) {
  ASSERT_TRUE(lfsim::io::single_threaded()) << "the test process must be single-threaded to fork";
  lfsim::test::ScratchDir dir;
  std::vector<std::size_t> progress;
  lfsim::io::for_each_in_processes(
      40, 3, [&](std::size_t i) { mark(dir.path(), i); }, [&](std::size_t d) { progress.push_back(d); });
  std::vector<std::string> pids;
  for (std::size_t i = 0; i < 40; ++i) {
    std::ifstream in(dir.path() / std::to_string(i));
    std::string pid, more;
    ASSERT_TRUE(std::getline(in, pid)) << "item " << i << " not made";
    EXPECT_FALSE(std::getline(in, more)) << "item " << i << " made twice";
    EXPECT_NE(pid, std::to_string(::getpid())) << "item " << i << " made in the parent";
    pids.push_back(pid);
  }
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back(), 40u);
  for (std::size_t k = 1; k < progress.size(); ++k) EXPECT_GT(progress[k], progress[k - 1]);
}

TEST(ProcessPool, NoItemsIsNoWork) {
  std::size_t last = 99;
  lfsim::io::for_each_in_processes(0, 4, [](std::size_t) { FAIL(); }, [&](std::size_t d) { last = d; });
  EXPECT_EQ(last, 0u);
}

TEST(ProcessPool, AnItemThatThrowsIsNamedWithItsMessageAndStopsThePool) {
  lfsim::test::ScratchDir dir;
  try {
    lfsim::io::for_each_in_processes(1000, 2, [&](std::size_t i) {
      if (i == 5) throw std::invalid_argument("bad value 5");
      mark(dir.path(), i);
    });
    FAIL() << "no exception";
  } catch (const lfsim::io::ItemFailed& e) {
    EXPECT_EQ(e.item(), 5u);
    EXPECT_EQ(e.reason(), "bad value 5");
    EXPECT_STREQ(e.what(), "item 5: bad value 5");
  }
  // The other worker stopped at its next item, far short of the 1000.
  std::size_t made = 0;
  for ([[maybe_unused]] const auto& f : fs::directory_iterator(dir.path())) ++made;
  EXPECT_LT(made, 999u);
}

TEST(ProcessPool, AWorkerThatDiesIsNamedWithItsItemAndSignal) {
  try {
    lfsim::io::for_each_in_processes(4, 2, [](std::size_t i) {
      if (i == 2) std::raise(SIGKILL);
    });
    FAIL() << "no exception";
  } catch (const lfsim::io::ItemFailed& e) {
    EXPECT_EQ(e.item(), 2u);
    EXPECT_EQ(e.reason().rfind("worker process killed by signal 9", 0), 0u) << e.reason();
  }
}

TEST(ProcessPool, RefusesToForkAProcessWithOtherThreads) {
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  std::thread other([&] {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return release; });
  });
  EXPECT_FALSE(lfsim::io::single_threaded());
  EXPECT_THROW(lfsim::io::for_each_in_processes(2, 2, [](std::size_t) {}), std::logic_error);
  {
    const std::lock_guard<std::mutex> lock(m);
    release = true;
  }
  cv.notify_one();
  other.join();
}

}  // namespace
