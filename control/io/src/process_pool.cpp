#include "lfsim/io/process_pool.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

namespace lfsim::io {
namespace {

static_assert(std::atomic<std::uint64_t>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the children share these counters through memory, not through a lock");

constexpr std::uint64_t kIdle = ~std::uint64_t{0};  // a worker between items
constexpr std::size_t kMaxMessage = 4000;           // bytes of a failed item's message (a pipe holds 64 KiB)

// The pool's state, in one anonymous shared mapping: the next item to take, the items
// done, the stop flag, and the item each worker holds.
struct Shared {
  std::atomic<std::uint64_t> next{0}, done{0};
  std::atomic<int> stop{0};
};

class Mapping {
 public:
  explicit Mapping(std::size_t bytes) : bytes_(bytes) {
    void* p = ::mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::system_error(errno, std::generic_category(), "process pool: mmap");
    data_ = p;
  }
  ~Mapping() { ::munmap(data_, bytes_); }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  void* data() const { return data_; }

 private:
  std::size_t bytes_;
  void* data_ = nullptr;
};

void write_all(int fd, const std::string& text) {
  const char* p = text.data();
  std::size_t left = std::min(text.size(), kMaxMessage);
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

std::string read_all(int fd) {
  std::string out;
  char buf[1024];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return out;
    out.append(buf, static_cast<std::size_t>(n));
  }
}

// A child's life: items until none is left or the pool stops. Never returns.
[[noreturn]] void worker(Shared& shared, std::atomic<std::uint64_t>& holding, std::size_t count, int message_fd,
                         pid_t parent, const std::function<void(std::size_t)>& work) {
  // Dies with the parent (a SIGKILL of lfsim must not leave its workers running on); the
  // parent may have died before the call.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(3);
  int status = 0;
  while (shared.stop.load() == 0) {
    const std::uint64_t i = shared.next.fetch_add(1);
    if (i >= count) break;
    holding.store(i);
    try {
      work(static_cast<std::size_t>(i));
    } catch (const std::exception& e) {
      write_all(message_fd, e.what());
      status = 1;
    } catch (...) {
      write_all(message_fd, "unknown exception");
      status = 1;
    }
    if (status != 0) {
      shared.stop.store(1);
      break;
    }
    holding.store(kIdle);
    shared.done.fetch_add(1);
  }
  ::close(message_fd);
  // _exit: no atexit handlers or static destructors of the parent's state, and no flush of
  // stdio buffers the parent still owns.
  ::_exit(status);
}

}  // namespace

bool single_threaded() {
  std::error_code ec;
  std::size_t threads = 0;
  for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end; it.increment(ec))
    ++threads;
  return !ec && threads == 1;
}

void for_each_in_processes(std::size_t count, unsigned workers, const std::function<void(std::size_t)>& work,
                           const std::function<void(std::size_t)>& progress) {
  if (count == 0) {
    if (progress) progress(0);
    return;
  }
  if (!single_threaded()) throw std::logic_error("process pool: this process runs other threads; it must not fork");
  const std::size_t n = std::max<std::size_t>(1, std::min<std::size_t>(workers, count));
  Mapping mapping(sizeof(Shared) + n * sizeof(std::atomic<std::uint64_t>));
  auto* shared = new (mapping.data()) Shared;
  auto* holding = reinterpret_cast<std::atomic<std::uint64_t>*>(static_cast<char*>(mapping.data()) + sizeof(Shared));
  for (std::size_t k = 0; k < n; ++k) new (&holding[k]) std::atomic<std::uint64_t>(kIdle);

  struct Child {
    pid_t pid = -1;
    int message_fd = -1;
    int status = 0;
    bool running = false;
  };
  std::vector<Child> children(n);
  const pid_t self = ::getpid();
  std::fflush(nullptr);  // or the children would inherit, and could write, what is buffered
  std::string start_error;
  for (std::size_t k = 0; k < n; ++k) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) {
      start_error = std::string("process pool: pipe: ") + std::strerror(errno);
      break;
    }
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      worker(*shared, holding[k], count, fds[1], self, work);
    }
    ::close(fds[1]);
    if (pid < 0) {
      ::close(fds[0]);
      start_error = std::string("process pool: fork: ") + std::strerror(errno);
      break;
    }
    children[k] = {pid, fds[0], 0, true};
  }
  if (!start_error.empty()) shared->stop.store(1);

  // Wait, reporting progress; a child that fails stops the others at their next item.
  std::size_t reported = ~std::size_t{0};
  std::size_t running = 0;
  for (const Child& c : children) running += c.running ? 1 : 0;
  while (running > 0) {
    for (Child& c : children) {
      if (!c.running) continue;
      const pid_t r = ::waitpid(c.pid, &c.status, WNOHANG);
      if (r == c.pid || (r < 0 && errno != EINTR)) {
        c.running = false;
        --running;
        if (r < 0 || !WIFEXITED(c.status) || WEXITSTATUS(c.status) != 0) shared->stop.store(1);
      }
    }
    const auto done = static_cast<std::size_t>(shared->done.load());
    if (progress && done != reported) progress(reported = done);
    if (running > 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  // The first failure, in worker order (the item a worker held says which).
  for (std::size_t k = 0; k < n; ++k) {
    Child& c = children[k];
    if (c.pid < 0) continue;
    const std::string message = read_all(c.message_fd);
    ::close(c.message_fd);
    c.message_fd = -1;
    const bool failed = WIFSIGNALED(c.status) || (WIFEXITED(c.status) && WEXITSTATUS(c.status) != 0);
    if (!failed) continue;
    std::string reason = message;
    if (WIFSIGNALED(c.status)) {
      reason = "worker process killed by signal " + std::to_string(WTERMSIG(c.status)) + " (" +
               strsignal(WTERMSIG(c.status)) + ")";
    } else if (reason.empty()) {
      reason = "worker process exited with status " + std::to_string(WEXITSTATUS(c.status));
    }
    const std::uint64_t item = holding[k].load();
    for (Child& rest : children)
      if (rest.message_fd >= 0) ::close(rest.message_fd), rest.message_fd = -1;
    if (item == kIdle) throw std::runtime_error("process pool: " + reason);
    throw ItemFailed(static_cast<std::size_t>(item), reason);
  }
  if (!start_error.empty()) throw std::runtime_error(start_error);
  if (shared->done.load() != count)
    throw std::runtime_error("process pool: " + std::to_string(shared->done.load()) + " of " + std::to_string(count) +
                             " items done");
}

}  // namespace lfsim::io
