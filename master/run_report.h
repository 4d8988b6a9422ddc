// What a run measured, written to metrics.json and printed as the result
// table (docs/map_format.md "Outputs of a run").
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/map/evaluation.h"
#include "common/map/map_stats.h"
#include "proto/messages.h"

namespace dpba {

struct StageReport {
  explicit StageReport(std::string stage_name) : name(std::move(stage_name)) {}

  std::string name;  // init, pgo, augment, cluster, pba, dpba
  bool ran = true;
  std::string skipped_reason;  // when !ran
  bool failed = false;         // the run ended here
  // Of a solver stage: Ceres' termination type (CONVERGENCE, NO_CONVERGENCE,
  // USER_SUCCESS, USER_FAILURE, FAILURE) and message; of a failed stage, the
  // error.
  std::string termination;
  std::string message;
  std::optional<AteResult> ate;  // of the poses after the stage
  double time_s = 0.0;           // wall time of the stage
  // Stage-specific figures (costs, counts, iterations), in this order.
  std::vector<std::pair<std::string, double>> figures;
};

struct RunReport {
  std::string map_directory;
  MapStats map_stats;
  Alignment alignment = Alignment::kSim3;
  std::vector<StageReport> stages;
  // The master's peak RSS in each stage, in bytes, in order: read (the
  // map), init, pgo, augment, cluster, pba, or dpba_setup,
  // dpba_outer_loop and dpba_finish (RunDpba) and dpba (all of it); each
  // from the RSS at the stage's start when ResetPeakRss works, else the
  // process's peak so far.
  std::vector<std::pair<std::string, int64_t>> master_peak_rss;
  bool master_peak_rss_per_stage = false;  // ResetPeakRss worked
  // The master's RSS before it read the map (the process's base), bytes.
  int64_t master_base_rss = 0;
  // Rank 0 first, then each worker as it reported itself.
  std::vector<proto::WorkerReport> ranks;
  double total_time_s = 0.0;
};

std::string RunReportToJson(const RunReport& report);
// The human-readable table printed at the end of a run.
std::string RunReportToTable(const RunReport& report);

}  // namespace dpba
