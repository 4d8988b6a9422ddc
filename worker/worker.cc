#include "worker/worker.h"

#include <spdlog/spdlog.h>

#include "common/util/logging.h"
#include "worker/local_solver.h"

namespace dpba {
namespace {

constexpr int kMasterRank = 0;

}  // namespace

int RunWorker(proto::Communicator& comm) {
  LocalSolverTimes times;
  const auto describe = [&] {
    proto::WorkerReport report = proto::DescribeRank(comm);
    report.local_update_cpu_seconds = times.local_update_cpu_seconds;
    report.local_update_wall_seconds = times.local_update_wall_seconds;
    report.wait_seconds = times.wait_seconds;
    report.num_observations = times.num_observations;
    return report;
  };
  while (true) {
    proto::ControlMessage control;
    try {
      control =
          comm.Recv<proto::ControlMessage>(kMasterRank, proto::Tag::kControl);
      if (control.command == proto::Command::kConfigure) {
        LoggingOptions logging;
        logging.level = control.log_level;
        std::string why;
        if (!logging.Check(&why)) throw std::invalid_argument(why);
        SetupLogging("worker", comm.rank(), logging);
        spdlog::debug("log level {}", logging.level);
        comm.Send(describe(), kMasterRank, proto::Tag::kWorkerReport);
        continue;
      }
      if (control.command == proto::Command::kSolve) {
        const LocalSolverTimes solve =
            ServeLocalUpdates(comm, control.num_clusters, control.restore);
        times.local_update_cpu_seconds += solve.local_update_cpu_seconds;
        times.local_update_wall_seconds += solve.local_update_wall_seconds;
        times.wait_seconds += solve.wait_seconds;
        times.num_observations = solve.num_observations;
        continue;
      }
    } catch (const std::exception& e) {
      if (comm.in_exchange()) {
        // Inside the solver's exchange the master waits for another message
        // (or is blocked sending one): end the whole job.
        spdlog::critical("{}; aborting every rank", e.what());
        comm.Abort(1);
      }
      // The master cannot be trusted to listen after a broken message, but
      // it is still waiting for a report: tell it what went wrong.
      proto::WorkerReport report = describe();
      report.error = e.what();
      spdlog::error("{}", report.error);
      comm.Send(report, kMasterRank, proto::Tag::kWorkerReport);
      return 1;
    }
    if (control.command == proto::Command::kAbort) {
      spdlog::debug("master aborted the run: {}", control.reason);
      return 1;
    }
    comm.Send(describe(), kMasterRank, proto::Tag::kWorkerReport);
    return 0;
  }
}

}  // namespace dpba
