#include "camera/row_pool.hpp"

#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace lfsim::sim::camera_detail {
namespace {

// Fewer rows than this per band and the hand-over (a few microseconds) costs more than
// the band: a frame of a test-sized image stays on one thread.
constexpr int kMinRowsPerBand = 16;

// `workers` threads that wait on a condition variable for the next job: a job is a
// number of bands, band 0 run by the caller and band k by worker k - 1.
class RowPool {
 public:
  explicit RowPool(int workers) : pid_(::getpid()) {
    threads_.reserve(static_cast<std::size_t>(workers));
    try {
      for (int k = 0; k < workers; ++k) threads_.emplace_back([this, k] { work(k + 1); });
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

  // Runs band(k) for k in [0, bands), bands <= workers() + 1.
  void run(int bands, const std::function<void(int)>& band) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      job_ = &band;
      bands_ = bands;
      pending_ = bands - 1;
      error_ = nullptr;
      ++generation_;
    }
    start_.notify_all();
    std::exception_ptr mine;
    try {
      band(0);
    } catch (...) {
      mine = std::current_exception();
    }
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
    if (mine) std::rethrow_exception(mine);
    if (error_) std::rethrow_exception(error_);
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

  void work(int index) {
    std::uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (index >= bands_) continue;  // a job with fewer bands than workers
      const std::function<void(int)>* job = job_;
      lock.unlock();
      std::exception_ptr failed;
      try {
        (*job)(index);
      } catch (...) {
        failed = std::current_exception();
      }
      lock.lock();
      if (failed && !error_) error_ = failed;
      if (--pending_ == 0) done_.notify_one();
    }
  }

  const pid_t pid_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* job_ = nullptr;
  int bands_ = 0, pending_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;
};

// `busy` is held for a whole job, so one camera's frame at a time uses the pool; a
// camera that finds it taken runs its frame on its own thread (the same bytes).
std::mutex pool_mutex;  // guards `pool` itself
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

void for_row_bands(int threads, int rows, const std::function<void(int, int)>& part) {
  const int bands = std::clamp(rows / kMinRowsPerBand, 1, std::max(1, threads));
  if (bands == 1) {
    part(0, rows);
    return;
  }
  std::unique_lock<std::mutex> job(busy, std::try_to_lock);
  if (!job.owns_lock()) {
    part(0, rows);
    return;
  }
  RowPool* p = nullptr;
  {
    const std::lock_guard<std::mutex> lock(pool_mutex);
    if (holder.pool && (holder.pool->pid() != ::getpid() || holder.pool->workers() < bands - 1))
      holder.reset();  // idle (we hold `busy`): joins a smaller pool's workers
    if (!holder.pool) {
      try {
        holder.pool = new RowPool(bands - 1);
      } catch (const std::system_error&) {
        part(0, rows);  // no thread to be had: the same bytes on this one
        return;
      }
    }
    p = holder.pool;
  }
  // Band k covers [k rows / bands, (k + 1) rows / bands).
  p->run(bands, [&](int k) {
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
