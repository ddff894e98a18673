// CPU time of the whole process, for benchmark counters: llvmpipe's rasteriser threads
// are counted, so on a loaded machine this, not the wall time, says what a frame costs.
#pragma once

#include <sys/resource.h>

namespace lfsim::test {

// User plus system seconds of every thread of the process so far (getrusage).
inline double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace lfsim::test
