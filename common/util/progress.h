// Progress lines of a long phase with a count of steps: the steps done, the
// time so far and the time left at the mean rate so far.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace dpba {

// "<phase> 120/480 (25 %), 12.3 s, about 37 s left" while done < total (no
// time left while done is 0), "<phase> 480/480 done in 49.1 s" once done >=
// total; the time left is the remaining steps at the mean rate so far.
std::string FormatProgress(const std::string& phase, int64_t done,
                           int64_t total, double elapsed_seconds);

// Logs FormatProgress through spdlog::info as steps are done: at most once
// per min_interval_seconds while the phase runs, and once at Finish().
class ProgressLog {
 public:
  // Seconds since the phase started.
  using ElapsedSeconds = std::function<double()>;

  // Starts the phase of `total` (>= 0) steps now; `elapsed_seconds`, when
  // given, replaces the steady clock (for tests).
  ProgressLog(std::string phase, int64_t total,
              double min_interval_seconds = 5.0,
              ElapsedSeconds elapsed_seconds = {});

  // `steps` more are done; logs a line when min_interval_seconds have passed
  // since the last one (or the start) and steps remain.
  void Advance(int64_t steps = 1);
  // Logs the line of the steps done so far: the final line once all are.
  void Finish();

  int64_t done() const { return done_; }

 private:
  const std::string phase_;
  const int64_t total_;
  const double min_interval_seconds_;
  const ElapsedSeconds elapsed_seconds_;
  int64_t done_ = 0;
  double last_line_seconds_ = 0.0;
};

}  // namespace dpba
