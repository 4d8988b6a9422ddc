#include "worker/worker.h"

#include <spdlog/spdlog.h>

#include "common/util/logging.h"
#include "worker/local_solver.h"

namespace dpba {
namespace {

constexpr int kMasterRank = 0;

}  // namespace

int RunWorker(proto::Communicator& comm) {
  SetupLogging("worker", comm.rank(), LoggingOptions{});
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
        continue;
      }
      if (control.command == proto::Command::kSolve) {
        ServeLocalUpdates(comm, control.num_clusters);
        continue;
      }
    } catch (const std::exception& e) {
      // The master cannot be trusted to listen after a broken message, but
      // it is still waiting for a report: tell it what went wrong.
      proto::WorkerReport report = proto::DescribeRank(comm);
      report.error = e.what();
      spdlog::error("{}", report.error);
      comm.Send(report, kMasterRank, proto::Tag::kWorkerReport);
      return 1;
    }
    if (control.command == proto::Command::kAbort) {
      spdlog::debug("master aborted the run: {}", control.reason);
      return 1;
    }
    comm.Send(proto::DescribeRank(comm), kMasterRank,
              proto::Tag::kWorkerReport);
    return 0;
  }
}

}  // namespace dpba
