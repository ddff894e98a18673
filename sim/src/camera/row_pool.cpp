#include "camera/row_pool.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace lfsim::sim::camera_detail {
namespace {

// Fewer rows than this per band and the hand-over costs more than the band: a frame of
// a test-sized image gets a few bands, a one-row image one.
constexpr int kMinRowsPerBand = 16;
// How long the caller spins for workers still in their last band before it sleeps: a
// band takes tens of microseconds, and a thread that sleeps may wait far longer to run
// again on a busy machine.
constexpr std::chrono::microseconds kCallerSpin{100};
// How long a worker spins for the next job before it sleeps: a frame's ISP pass follows
// its sensor pass within microseconds, and waking a sleeping thread (on a virtual
// machine, a halted virtual CPU) costs more than that.
constexpr std::chrono::microseconds kWorkerSpin{50};

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Spins until done() or `limit` has passed; whether done() held.
template <typename Done>
bool spin_until(Done done, std::chrono::microseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  for (int i = 0;; ++i) {
    if (done()) return true;
    cpu_relax();
    if ((i & 63) == 63 && std::chrono::steady_clock::now() >= end) return done();
  }
}

// One split: bands taken in order from `next` by whoever is free.
struct Job {
  const std::function<void(int)>* band = nullptr;
  int bands = 0;
  int helpers = 0;  // workers that may join
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;

  void drain() {
    for (;;) {
      const int k = next.fetch_add(1, std::memory_order_relaxed);
      if (k >= bands) return;
      try {
        (*band)(k);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  }
};

// `workers` threads that sleep on a condition variable until a job is posted, then take
// its bands until none is left.
class RowPool {
 public:
  explicit RowPool(int workers) : pid_(::getpid()) {
    threads_.reserve(static_cast<std::size_t>(workers));
    try {
      for (int k = 0; k < workers; ++k) threads_.emplace_back([this] { work(); });
    } catch (...) {
      stop();  // a thread that could not start: join those that did
      throw;
    }
  }
  ~RowPool() { stop(); }
  RowPool(const RowPool&) = delete;
  RowPool& operator=(const RowPool&) = delete;

  int workers() const { return static_cast<int>(threads_.size()); }
  pid_t pid() const { return pid_; }

  // Runs band(k) for k in [0, bands) on the caller and up to `helpers` workers.
  void run(int bands, int helpers, const std::function<void(int)>& band) {
    Job job;
    job.band = &band;
    job.bands = bands;
    job.helpers = helpers;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      joined_ = 0;
      generation_.fetch_add(1, std::memory_order_relaxed);
    }
    start_.notify_all();
    job.drain();
    {
      // No worker joins from here on; those inside are in their last band (every band
      // is taken), and leaving the job is their last touch of it.
      const std::lock_guard<std::mutex> lock(mutex_);
      job_ = nullptr;
    }
    if (!spin_until([this] { return active_.load(std::memory_order_acquire) == 0; }, kCallerSpin)) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return active_.load(std::memory_order_acquire) == 0; });
    }
    if (job.error) std::rethrow_exception(job.error);
  }

 private:
  void stop() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  void work() {
    std::uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      if (!stop_ && generation_.load(std::memory_order_relaxed) == seen) {
        lock.unlock();
        spin_until([&] { return generation_.load(std::memory_order_relaxed) != seen; }, kWorkerSpin);
        lock.lock();
      }
      start_.wait(lock, [&] { return stop_ || generation_.load(std::memory_order_relaxed) != seen; });
      if (stop_) return;
      seen = generation_.load(std::memory_order_relaxed);
      if (!job_ || joined_ >= job_->helpers) continue;  // over, or enough helpers
      Job* job = job_;
      ++joined_;
      active_.fetch_add(1, std::memory_order_relaxed);
      lock.unlock();
      job->drain();
      lock.lock();
      // Release: the caller that reads 0 sees every row this worker wrote.
      if (active_.fetch_sub(1, std::memory_order_acq_rel) == 1) done_.notify_one();
    }
  }

  const pid_t pid_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  Job* job_ = nullptr;  // the job open to workers, under mutex_
  int joined_ = 0;      // workers that joined it
  std::atomic<std::uint64_t> generation_{0};  // written under mutex_, read also outside it
  std::atomic<int> active_{0};  // workers inside a job
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

// `busy` is held for a whole split, so one camera's frame at a time uses the pool; a
// camera that finds it taken runs its frame on its own thread (the same bytes).
std::mutex pool_mutex;  // guards `holder`
std::mutex busy;

// The process's pool. One inherited through fork() has no threads in this process: it
// can be neither joined nor destroyed, so it is dropped unfreed (a child that inherits
// one exits soon; the parent's own threads are its to join).
struct PoolHolder {
  RowPool* pool = nullptr;
  void reset() {
    if (pool && pool->pid() == ::getpid()) delete pool;
    pool = nullptr;
  }
  ~PoolHolder() { reset(); }
};
PoolHolder holder;

}  // namespace

void for_row_bands(int threads, int rows, const std::function<void(int, int)>& part, int bands_per_thread) {
  threads = std::max(1, threads);
  const int bands = std::clamp(rows / kMinRowsPerBand, 1, threads * std::max(1, bands_per_thread));
  if (threads == 1 || bands == 1) {
    part(0, rows);
    return;
  }
  std::unique_lock<std::mutex> job(busy, std::try_to_lock);
  if (!job.owns_lock()) {
    part(0, rows);
    return;
  }
  const int helpers = std::min(threads, bands) - 1;
  RowPool* p = nullptr;
  {
    const std::lock_guard<std::mutex> lock(pool_mutex);
    if (holder.pool && (holder.pool->pid() != ::getpid() || holder.pool->workers() < helpers))
      holder.reset();  // idle (we hold `busy`): joins a smaller pool's workers
    if (!holder.pool) {
      try {
        holder.pool = new RowPool(helpers);
      } catch (const std::system_error&) {
        holder.pool = nullptr;
      }
    }
    p = holder.pool;
  }
  if (!p) {
    part(0, rows);  // no thread to be had: the same bytes on this one
    return;
  }
  // Band k covers [k rows / bands, (k + 1) rows / bands).
  p->run(bands, helpers, [&](int k) {
    const int y0 = static_cast<int>(static_cast<long long>(k) * rows / bands);
    const int y1 = static_cast<int>(static_cast<long long>(k + 1) * rows / bands);
    part(y0, y1);
  });
}

void release_row_pool() {
  const std::lock_guard<std::mutex> job(busy);
  const std::lock_guard<std::mutex> lock(pool_mutex);
  holder.reset();
}

}  // namespace lfsim::sim::camera_detail
