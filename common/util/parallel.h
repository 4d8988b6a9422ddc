// A parallel loop over independent tasks on short-lived threads.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace dpba {

// Runs body(task, thread) for every task in [0, num_tasks) on
// min(num_threads, num_tasks) threads, the calling one being thread 0; each
// thread takes the next task when it is done with one, so which thread runs
// a task varies from run to run: results must depend on the task only.
// thread < num_threads indexes per-thread scratch. The first exception a
// task throws is rethrown here once all threads have stopped (the tasks not
// yet started are skipped).
template <class Body>
void ParallelFor(size_t num_tasks, int num_threads, const Body& body) {
  const size_t num_workers = std::max<size_t>(
      1, std::min(num_tasks, static_cast<size_t>(std::max(num_threads, 1))));
  std::atomic<size_t> next_task{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&](size_t thread) {
    for (size_t task = next_task++; task < num_tasks && !failed;
         task = next_task++) {
      try {
        body(task, thread);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> workers;
  for (size_t thread = 1; thread < num_workers; ++thread) {
    workers.emplace_back(run, thread);
  }
  run(0);
  for (std::thread& worker : workers) worker.join();
  if (error) std::rethrow_exception(error);
}

// Task k of ParallelFor over [0, n) split into tasks of `grain` items:
// items [k grain, min(n, (k + 1) grain)).
inline size_t NumGrains(size_t n, size_t grain) {
  return (n + grain - 1) / grain;
}

}  // namespace dpba
