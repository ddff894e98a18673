// Splitting the CMOS model's rows over threads: one persistent pool per process, made
// on first use and remade after a fork (a child inherits the pool's memory but none of
// its threads). Every pass split this way computes each output row exactly as the
// serial loop does (the noise is counter-based, see noise.hpp), so the bytes do not
// depend on the thread count; passes that reduce over rows keep per-row partial results
// and sum them in row order afterwards.
#pragma once

#include <functional>

namespace lfsim::sim::camera_detail {

// Calls part(y0, y1) for `threads` contiguous bands [y0, y1) covering [0, rows), band 0
// on the calling thread and the others on the pool's workers; returns when all are done
// and rethrows the first exception one threw. One band (threads <= 1, too few rows, or
// the pool busy with another camera's frame) runs part(0, rows) in the caller.
void for_row_bands(int threads, int rows, const std::function<void(int y0, int y1)>& part);

// Joins and frees the pool's workers (none is running a band: call it between frames),
// so that the process is single-threaded again, e.g. before it forks worker processes.
// The next split makes a new pool.
void release_row_pool();

}  // namespace lfsim::sim::camera_detail
