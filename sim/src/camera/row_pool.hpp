// Splitting the CMOS model's rows over threads: one persistent pool per process, made
// on first use and remade after a fork (a child inherits the pool's memory but none of
// its threads). Every pass split this way computes each output row exactly as the
// serial loop does (the noise is counter-based, see noise.hpp), so the bytes do not
// depend on the thread count or on which thread ran which rows; passes that reduce over
// rows keep per-row partial results and sum them in row order afterwards.
#pragma once

#include <functional>

namespace lfsim::sim::camera_detail {

// Calls part(y0, y1) on contiguous bands [y0, y1) that cover [0, rows) once each, on the
// calling thread and on up to threads - 1 of the pool's workers, and returns when every
// band is done, rethrowing the first exception a band threw. The bands are small
// (about rows / (threads * bands_per_thread)) and each thread takes the next free one,
// so the caller never waits for a worker that has not started: a worker late to wake
// (a loaded machine) leaves its bands to the caller. One band (threads <= 1, too few
// rows, or the pool busy with another camera's frame) runs part(0, rows) in the caller.
// `bands_per_thread` 1 suits a part with a set-up cost (an OpenCV filter).
void for_row_bands(int threads, int rows, const std::function<void(int y0, int y1)>& part, int bands_per_thread = 8);

// Joins and frees the pool's workers (none is running a band: call it between frames),
// so that the process is single-threaded again, e.g. before it forks worker processes.
// The next split makes a new pool.
void release_row_pool();

}  // namespace lfsim::sim::camera_detail
