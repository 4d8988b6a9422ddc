#include "common/util/progress.h"

#include <chrono>
#include <utility>

#include <spdlog/spdlog.h>

#include "common/util/timer.h"

namespace dpba {

std::string FormatProgress(const std::string& phase, int64_t done,
                           int64_t total, double elapsed_seconds) {
  if (done >= total) {
    return fmt::format("{} {}/{} done in {:.1f} s", phase, done, total,
                       elapsed_seconds);
  }
  std::string line = fmt::format("{} {}/{} ({} %), {:.1f} s", phase, done,
                                 total, 100 * done / total, elapsed_seconds);
  if (done > 0) {
    const double seconds_left =
        elapsed_seconds / static_cast<double>(done) * (total - done);
    line += fmt::format(", about {:.0f} s left", seconds_left);
  }
  return line;
}

ProgressLog::ProgressLog(std::string phase, int64_t total,
                         double min_interval_seconds,
                         ElapsedSeconds elapsed_seconds)
    : phase_(std::move(phase)),
      total_(total),
      min_interval_seconds_(min_interval_seconds),
      elapsed_seconds_(elapsed_seconds
                           ? std::move(elapsed_seconds)
                           : [start = std::chrono::steady_clock::now()] {
                               return SecondsSince(start);
                             }) {}

void ProgressLog::Advance(int64_t steps) {
  done_ += steps;
  if (done_ >= total_) return;
  const double elapsed = elapsed_seconds_();
  if (elapsed - last_line_seconds_ < min_interval_seconds_) return;
  last_line_seconds_ = elapsed;
  spdlog::info(FormatProgress(phase_, done_, total_, elapsed));
}

void ProgressLog::Finish() {
  spdlog::info(FormatProgress(phase_, done_, total_, elapsed_seconds_()));
}

}  // namespace dpba
