#include "master/master.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <spdlog/spdlog.h>

#include "master/config.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/map/map_io.h"
#include "common/util/timer.h"
#include "master/pipeline.h"
#include "master/run_report.h"

namespace dpba {
namespace {

constexpr char kUsage[] =
    "usage: mpirun -np N dpba_master CONFIG.yaml\n"
    "  N = 1 runs the central solver on rank 0; N > 1 adds N-1 workers.\n"
    "  CONFIG.yaml names the input map (map:) and the output folder (output:);\n"
    "  see the README for every key.\n";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void SendToAllWorkers(proto::Communicator& comm,
                      const proto::ControlMessage& control) {
  for (int rank = 1; rank < comm.size(); ++rank) {
    comm.Send(control, rank, proto::Tag::kControl);
  }
}

// Tells the workers to finish and collects their reports, in rank order.
std::vector<proto::WorkerReport> FinishWorkers(proto::Communicator& comm) {
  SendToAllWorkers(comm, proto::ControlMessage{});
  std::vector<proto::WorkerReport> reports;
  for (int rank = 1; rank < comm.size(); ++rank) {
    proto::WorkerReport report =
        comm.Recv<proto::WorkerReport>(rank, proto::Tag::kWorkerReport);
    if (!report.error.empty()) {
      throw std::runtime_error("worker " + std::to_string(rank) +
                               " failed: " + report.error);
    }
    reports.push_back(std::move(report));
  }
  return reports;
}

int Run(const std::vector<std::string>& args, proto::Communicator& comm,
        bool* workers_released) {
  const auto start = std::chrono::steady_clock::now();
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << kUsage;
    *workers_released = true;
    FinishWorkers(comm);
    return 0;
  }
  if (args.size() != 1) {
    throw UsageError("expected exactly one argument, the config file");
  }
  const RunConfig config = LoadRunConfig(args[0]);
  SetupLogging("master", 0, config.logging);
  spdlog::info("dpba_master on {} rank(s); config {}", comm.size(), args[0]);

  CreateDirectories(config.output);
  WriteFileAtomic(config.output + "/config.yaml", RunConfigToYaml(config));

  RunReport report;
  report.map_directory = config.map;
  report.alignment = config.evaluation.alignment;

  const auto load_start = std::chrono::steady_clock::now();
  Map map = ReadMap(config.map);
  report.map_stats = ComputeMapStats(map);
  spdlog::info("loaded {} keyframes, {} points, {} observations in {:.2f} s",
               report.map_stats.num_frames, report.map_stats.num_points,
               report.map_stats.num_observations, SecondsSince(load_start));
  const int num_workers = comm.size() - 1;
  if (num_workers > 0) {
    spdlog::warn(
        "the distributed solver is not available yet: rank 0 clusters the "
        "map for {} worker(s), then runs the central pba",
        num_workers);
  }
  RunPipeline(config, num_workers, &map, &report);

  *workers_released = true;
  std::vector<proto::WorkerReport> worker_reports = FinishWorkers(comm);
  report.ranks.push_back(proto::DescribeRank(comm));
  for (proto::WorkerReport& worker : worker_reports) {
    report.ranks.push_back(std::move(worker));
  }
  report.total_time_s = SecondsSince(start);
  WriteFileAtomic(config.output + "/metrics.json", RunReportToJson(report));
  std::cout << RunReportToTable(report) << std::flush;
  spdlog::info("outputs in {}", config.output);
  return 0;
}

}  // namespace

int RunMaster(const std::vector<std::string>& args,
              proto::Communicator& comm) {
  bool workers_released = false;
  int exit_code = 1;
  std::string error;
  try {
    return Run(args, comm, &workers_released);
  } catch (const UsageError& e) {
    error = std::string(e.what()) + "\n" + kUsage;
    exit_code = 2;
  } catch (const InputError& e) {
    error = e.what();
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::cerr << "dpba_master: error: " << error << std::endl;
  if (!workers_released) {
    try {
      SendToAllWorkers(comm, proto::ControlMessage{proto::kProtocolVersion,
                                                   proto::Command::kAbort,
                                                   error});
    } catch (const std::exception& e) {
      std::cerr << "dpba_master: could not stop the workers: " << e.what()
                << std::endl;
    }
  }
  return exit_code;
}

}  // namespace dpba
