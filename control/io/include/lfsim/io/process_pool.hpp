// Work items run in child processes forked from this one, each taking the next item from a
// counter in shared memory. For work that must not share a process: Mesa's llvmpipe has
// one rasteriser per process (per screen), behind one mutex, so renderers on threads of
// one process take turns at it (docs/performance.md, "Campaigns"); in processes they draw
// at once. POSIX only.
#pragma once

#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>

namespace lfsim::io {

// Whether this process runs one thread only (Linux: /proc/self/task). A fork copies only
// the calling thread, so a process with others (a thread pool holding a lock) must not fork
// to do real work; false also where it cannot be told.
bool single_threaded();

// An item that failed: work(i) threw (reason = its what()), or its worker process died.
class ItemFailed : public std::runtime_error {
 public:
  ItemFailed(std::size_t item, const std::string& reason)
      : std::runtime_error("item " + std::to_string(item) + ": " + reason), item_(item), reason_(reason) {}
  std::size_t item() const { return item_; }
  const std::string& reason() const { return reason_; }

 private:
  std::size_t item_;
  std::string reason_;
};

// Runs work(i) for every i in [0, count), on min(workers, count) child processes, and
// returns when all are done. progress(done) is called in this process as items complete
// (at most every 0.1 s, and once at the end). Requires single_threaded() (std::logic_error
// otherwise). A work(i) that throws stops the pool: the other children finish the item in
// hand and take no new one, and this throws ItemFailed(i, what). A child that dies while
// on item i (a signal, an exit of its own) throws ItemFailed(i, "worker process killed by
// signal S (NAME)") (or "... exited with status N"); std::runtime_error for a pool that
// cannot start. The children end with _exit: work(i) must leave
// what it produces in files, not in this process's memory or in buffered stdio.
void for_each_in_processes(std::size_t count, unsigned workers, const std::function<void(std::size_t)>& work,
                           const std::function<void(std::size_t)>& progress = {});

}  // namespace lfsim::io
