#include "master/master.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>

#include <spdlog/spdlog.h>

#include "common/map/map_io.h"
#include "common/util/cli.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/memory.h"
#include "common/util/options.h"
#include "common/util/timer.h"
#include "master/checkpoint.h"
#include "master/config.h"
#include "master/outputs.h"
#include "master/pipeline.h"
#include "master/run_report.h"

namespace dpba {
namespace {

constexpr char kDescription[] =
    "dpba_master: photometric bundle adjustment of a direct SLAM map.\n"
    "Run it through MPI: mpirun -np N dpba_master CONFIG.yaml. Rank 0 is the\n"
    "master; N = 1 runs the central solver, N > 1 adds N-1 workers.\n"
    "Exit codes: 0 success, 1 bad input or a failed run, 2 usage, 3 stopped\n"
    "after a checkpoint on SIGUSR1 (continue with --resume).";

void SendToAllWorkers(proto::Communicator& comm,
                      const proto::ControlMessage& control) {
  for (int rank = 1; rank < comm.size(); ++rank) {
    comm.Send(control, rank, proto::Tag::kControl);
  }
}

// Every worker's report, in rank order; throws naming the first worker that
// reports an error.
std::vector<proto::WorkerReport> ReceiveWorkerReports(
    proto::Communicator& comm) {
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

// Tells the workers to finish and collects their reports.
std::vector<proto::WorkerReport> FinishWorkers(proto::Communicator& comm) {
  SendToAllWorkers(comm, proto::ControlMessage{});
  return ReceiveWorkerReports(comm);
}

// Warns about keys the config sets that this run does not use.
void WarnAboutUnusedKeys(const RunConfig& config, int num_workers,
                         const std::vector<std::string>& given_keys) {
  const auto unused_because = [&](const std::string& key) -> std::string {
    const auto in = [&](const char* section) {
      return key.rfind(std::string(section) + ".", 0) == 0;
    };
    const bool distributed = UsesDpba(config, num_workers);
    if (in("clustering") && num_workers == 0) return "the run has no workers";
    if (in("dpba") && !distributed) return "the solver is pba";
    if (in("pba") && distributed && key != "pba.pyramid.levels") {
      return "the solver is dpba (see dpba.local)";
    }
    if ((key == "dpba.coarse_outer_iterations" ||
         (in("pba.pyramid") && key != "pba.pyramid.levels")) &&
        config.pba.pyramid.levels == 1) {
      return "pba.pyramid.levels is 1";
    }
    if (key == "points_colour" &&
        config.points_colour == PointsColour::kCluster && num_workers == 0) {
      return "the run has no workers, so no clusters (intensity is used)";
    }
    if (in("pgo") && key != "pgo.enabled" && !config.pgo.enabled) {
      return "pgo.enabled is false";
    }
    if (in("augmentation") && key != "augmentation.enabled" &&
        !config.augmentation.enabled) {
      return "augmentation.enabled is false";
    }
    return "";
  };
  for (const std::string& key : given_keys) {
    const std::string reason = unused_because(key);
    if (!reason.empty()) spdlog::warn("{} has no effect: {}", key, reason);
  }
}

// The help text: the options, then every config key with its default.
std::string HelpText(const CLI::App& app) {
  RunConfig defaults;
  return app.help() + "\nConfig keys (file or --set), with their defaults:\n" +
         OptionsHelp(defaults);
}

struct CommandLine {
  std::string config;
  std::vector<std::string> overrides;
  bool print_config = false;
  bool resume = false;
};

int Run(const CommandLine& command_line, proto::Communicator& comm,
        bool* workers_released) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> given_keys;
  const RunConfig config =
      LoadRunConfig(command_line.config, command_line.overrides, &given_keys);
  if (command_line.print_config) {
    std::cout << RunConfigToYaml(config);
    *workers_released = true;
    FinishWorkers(comm);
    return kExitSuccess;
  }
  SetupLogging("master", 0, config.logging);
  proto::ControlMessage configure;
  configure.command = proto::Command::kConfigure;
  configure.log_level = config.logging.level;
  SendToAllWorkers(comm, configure);
  // Each worker acknowledges the configuration or says why it cannot serve
  // the run (another protocol version, say) before anything else is sent.
  ReceiveWorkerReports(comm);
  const int num_workers = comm.size() - 1;
  spdlog::info("dpba_master on {} rank(s); config {}", comm.size(),
               command_line.config);
  WarnAboutUnusedKeys(config, num_workers, given_keys);

  RunReport report;
  report.map_directory = config.map;
  report.alignment = config.evaluation.alignment;
  spdlog::info("reading the map {}", config.map);
  const auto load_start = std::chrono::steady_clock::now();
  report.master_base_rss = CurrentRssBytes();
  report.master_peak_rss_per_stage = ResetPeakRss();
  Map map = ReadMap(config.map);
  report.master_peak_rss.push_back({"read", PeakRssSinceResetBytes()});
  report.map_stats = ComputeMapStats(map);
  spdlog::info("loaded {} keyframes, {} points, {} observations in {:.2f} s",
               report.map_stats.num_frames, report.map_stats.num_points,
               report.map_stats.num_observations, SecondsSince(load_start));

  // --resume: the checkpoint of the interrupted run, read before the new
  // staging folder replaces its own, and written into the new one at once.
  const std::string config_yaml = RunConfigToYaml(config);
  std::optional<DpbaCheckpoint> resume;
  if (command_line.resume) {
    const std::string path =
        RunOutputs::StagingOf(config.output) + "/" + kCheckpointFile;
    if (!IsRegularFile(path)) {
      throw std::runtime_error("--resume: no checkpoint " + path +
                               " of an interrupted run");
    }
    std::string checkpoint_config;
    resume = ReadCheckpoint(path, &checkpoint_config);
    const std::string difference =
        ConfigDifference(checkpoint_config, config_yaml);
    if (!difference.empty()) {
      throw std::runtime_error(
          "--resume: the config is not the interrupted run's: " + difference);
    }
    spdlog::info("resuming from {} (after outer iteration {})", path,
                 resume->next_iteration);
  }
  RunOutputs outputs(config.output);
  WriteFileAtomic(outputs.Path("config.yaml"), config_yaml);
  if (resume) {
    WriteCheckpoint(outputs.Path(kCheckpointFile), config_yaml, *resume);
  }
  const auto finish_report = [&]() {
    report.total_time_s = SecondsSince(start);
    WriteFileAtomic(outputs.Path("metrics.json"), RunReportToJson(report));
    std::cout << RunReportToTable(report) << std::flush;
  };
  try {
    RunPipeline(config, outputs.staging(), num_workers, &map, &report, &comm,
                resume ? &*resume : nullptr);
  } catch (const DpbaStopped& stopped) {
    // The staging folder stays, with its checkpoint, for --resume.
    *workers_released = true;
    FinishWorkers(comm);
    spdlog::warn("dpba {}; continue with --resume", stopped.what());
    std::cerr << "dpba_master: " << stopped.what()
              << "; continue with: dpba_master " << command_line.config
              << " --resume" << std::endl;
    return kExitCheckpointed;
  } catch (const StageFailure& failure) {
    report.ranks.push_back(proto::DescribeRank(comm));
    finish_report();
    const std::string kept = outputs.Abandon();
    throw std::runtime_error(std::string(failure.what()) +
                             "; earlier outputs in " + config.output +
                             " are untouched, this run's are in " + kept);
  }

  *workers_released = true;
  std::vector<proto::WorkerReport> worker_reports = FinishWorkers(comm);
  report.ranks.push_back(proto::DescribeRank(comm));
  for (proto::WorkerReport& worker : worker_reports) {
    report.ranks.push_back(std::move(worker));
  }
  finish_report();
  outputs.Commit();
  spdlog::info("outputs in {}", config.output);
  return kExitSuccess;
}

}  // namespace

int RunMaster(int argc, char** argv, proto::Communicator& comm) {
  CLI::App app(kDescription, "dpba_master");
  app.set_help_flag();  // --help is handled below, to list the config keys
  bool help = false;
  CommandLine command_line;
  app.add_flag("-h,--help", help, "print this help, with every config key");
  app.add_option("config", command_line.config,
                 "the run's config file (YAML; keys below)");
  app.add_option("--set", command_line.overrides,
                 "override a config key: --set pba.max_iterations=20 (repeat "
                 "for more keys)")
      ->type_name("KEY=VALUE");
  app.add_flag("--resume", command_line.resume,
               "continue the interrupted dpba run of this config from its "
               "last checkpoint (<output>/.running/" +
                   std::string(kCheckpointFile) + ")");
  app.add_flag("--print-config", command_line.print_config,
               "print the effective config (every default written out) and "
               "exit without running");

  bool workers_released = false;
  std::string error;
  int exit_code = kExitFailure;
  try {
    const std::optional<int> parsed = ParseCommandLine(&app, argc, argv);
    if (parsed || help || command_line.config.empty()) {
      if (help) std::cout << HelpText(app);
      if (!parsed && !help) {
        std::cerr << "dpba_master: the config file is required\n"
                  << "Run with --help for the options.\n";
      }
      exit_code = parsed ? *parsed : help ? kExitSuccess : kExitUsage;
      workers_released = true;
      FinishWorkers(comm);
      return exit_code;
    }
    return Run(command_line, comm, &workers_released);
  } catch (const std::exception& e) {
    error = e.what();
  }
  std::cerr << "dpba_master: error: " << error << std::endl;
  if (comm.in_exchange()) {
    // The workers are inside the solver's exchange, where no control message
    // reaches them: end the whole job.
    std::cerr << "dpba_master: aborting every rank" << std::endl;
    comm.Abort(exit_code);
  }
  if (!workers_released) {
    try {
      SendToAllWorkers(
          comm, proto::ControlMessage{proto::kProtocolVersion,
                                      proto::Command::kAbort, error, ""});
    } catch (const std::exception& e) {
      std::cerr << "dpba_master: could not stop the workers: " << e.what()
                << std::endl;
    }
  }
  return exit_code;
}

}  // namespace dpba
