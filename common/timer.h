// Wall-clock durations for stage timings.
#pragma once

#include <chrono>

namespace dpba {

// Seconds of steady-clock time since `start`.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                       start)
      .count();
}

}  // namespace dpba
