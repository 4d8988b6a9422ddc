// Wall-clock durations for stage timings, and the process' CPU time.
#pragma once

#include <chrono>
#include <ctime>

namespace dpba {

// Seconds of steady-clock time since `start`.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

// CPU seconds used by all threads of the process so far. Unlike wall time
// it leaves out the time the process waited for a core, so single-threaded
// benchmarks on a shared machine read it too.
inline double ProcessCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * now.tv_nsec;
}

}  // namespace dpba
