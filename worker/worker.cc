#include "worker/worker.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include "common/memory.h"

namespace dpba {
namespace {

constexpr int kMasterRank = 0;

proto::WorkerReport MakeReport(const proto::Communicator& comm) {
  proto::WorkerReport report;
  report.rank = comm.rank();
  char hostname[256] = {};
  gethostname(hostname, sizeof(hostname) - 1);
  report.hostname = hostname;
  report.peak_rss_bytes = PeakRssBytes();
  report.bytes_sent = comm.bytes_sent();
  report.bytes_received = comm.bytes_received();
  return report;
}

}  // namespace

int RunWorker(proto::Communicator& comm) {
  proto::ControlMessage control;
  try {
    control = comm.Recv<proto::ControlMessage>(kMasterRank,
                                               proto::Tag::kControl);
  } catch (const std::exception& e) {
    // The master cannot be trusted to listen after a broken message, but it
    // is still waiting for a report: tell it what went wrong.
    proto::WorkerReport report = MakeReport(comm);
    report.error = e.what();
    spdlog::error("{}", report.error);
    comm.Send(report, kMasterRank, proto::Tag::kWorkerReport);
    return 1;
  }
  if (control.command == proto::Command::kAbort) {
    spdlog::debug("master aborted the run: {}", control.reason);
    return 1;
  }
  comm.Send(MakeReport(comm), kMasterRank, proto::Tag::kWorkerReport);
  return 0;
}

}  // namespace dpba
