#include "master/run_report.h"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace dpba {
namespace {

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string Megabytes(int64_t bytes) {
  return Format("%.1f MB", static_cast<double>(bytes) / 1e6);
}

}  // namespace

std::string RunReportToJson(const RunReport& report) {
  using nlohmann::json;
  const MapStats& s = report.map_stats;
  json root;
  root["map"] = {{"directory", report.map_directory},
                 {"frames", s.num_frames},
                 {"points", s.num_points},
                 {"observations", s.num_observations},
                 {"loops", s.num_loops},
                 {"measured_loops", s.num_measured_loops},
                 {"groundtruth_poses", s.num_groundtruth_poses},
                 {"graph_edges", s.num_graph_edges},
                 {"graph_components", s.num_graph_components},
                 {"largest_component_frames", s.largest_component_frames}};
  json ate = json::object();
  json stages = json::object();
  for (const StageReport& stage : report.stages) {
    json entry = {{"ran", stage.ran}, {"time_s", stage.time_s}};
    if (!stage.ran) entry["skipped_reason"] = stage.skipped_reason;
    if (stage.failed) entry["failed"] = true;
    if (!stage.termination.empty()) entry["termination"] = stage.termination;
    if (!stage.message.empty()) entry["message"] = stage.message;
    for (const auto& [name, value] : stage.figures) entry[name] = value;
    stages[stage.name] = entry;
    if (!stage.ate) continue;
    const AteResult& a = *stage.ate;
    ate[stage.name] = {{"alignment", ToString(report.alignment)},
                       {"pairs", a.num_pairs},
                       {"rmse", a.rmse},
                       {"mean", a.mean},
                       {"median", a.median},
                       {"std", a.std},
                       {"min", a.min},
                       {"max", a.max}};
  }
  root["ate"] = ate;
  root["stages"] = stages;
  root["total_time_s"] = report.total_time_s;
  json memory = {{"per_stage", report.master_peak_rss_per_stage},
                 {"base_rss_bytes", report.master_base_rss}};
  for (const auto& [stage, bytes] : report.master_peak_rss) {
    memory[stage + "_peak_rss_bytes"] = bytes;
  }
  root["master_memory"] = memory;
  json ranks = json::array();
  for (const proto::WorkerReport& rank : report.ranks) {
    ranks.push_back({{"rank", rank.rank},
                     {"role", rank.rank == 0 ? "master" : "worker"},
                     {"hostname", rank.hostname},
                     {"peak_rss_bytes", rank.peak_rss_bytes},
                     {"bytes_sent", rank.bytes_sent},
                     {"bytes_received", rank.bytes_received},
                     {"local_update_cpu_s", rank.local_update_cpu_seconds},
                     {"local_update_wall_s", rank.local_update_wall_seconds},
                     {"wait_s", rank.wait_seconds},
                     {"observations", rank.num_observations}});
  }
  root["ranks"] = ranks;
  return root.dump(2) + "\n";
}

std::string RunReportToTable(const RunReport& report) {
  const MapStats& s = report.map_stats;
  std::string out = "dpba result for " + report.map_directory + "\n";
  out += "  keyframes " + std::to_string(s.num_frames) + ", points " +
         std::to_string(s.num_points) + ", observations " +
         std::to_string(s.num_observations) + ", loop edges " +
         std::to_string(s.num_loops) + " (" +
         std::to_string(s.num_measured_loops) + " measured)\n";
  out += "  observation graph: " + std::to_string(s.num_graph_edges) +
         " edges, " + std::to_string(s.num_graph_components) +
         " component(s), largest " +
         std::to_string(s.largest_component_frames) + " keyframes\n";
  out += "\n  stage    ATE rmse [m]  ATE median [m]  ATE max [m]  time [s]\n";
  const StageReport* first_with_ate = nullptr;
  for (const StageReport& stage : report.stages) {
    char line[200];
    if (stage.failed) {
      std::snprintf(line, sizeof(line), "  %-7s  FAILED\n", stage.name.c_str());
    } else if (!stage.ran) {
      std::snprintf(line, sizeof(line), "  %-7s  skipped: %s\n",
                    stage.name.c_str(), stage.skipped_reason.c_str());
    } else if (stage.ate) {
      if (!first_with_ate) first_with_ate = &stage;
      std::snprintf(line, sizeof(line),
                    "  %-7s  %12.6f  %14.6f  %11.6f  %8.2f\n",
                    stage.name.c_str(), stage.ate->rmse, stage.ate->median,
                    stage.ate->max, stage.time_s);
    } else {
      std::snprintf(line, sizeof(line), "  %-7s  %12s  %14s  %11s  %8.2f\n",
                    stage.name.c_str(), "-", "-", "-", stage.time_s);
    }
    out += line;
  }
  if (first_with_ate) {
    out += "  ATE after " + ToString(report.alignment) + " alignment over " +
           std::to_string(first_with_ate->ate->num_pairs) + " keyframes\n";
  } else {
    out += "  (no ground truth: ATE not evaluated)\n";
  }
  for (const StageReport& stage : report.stages) {
    if (!stage.termination.empty() || !stage.message.empty()) {
      out += "  " + stage.name + ": " +
             (stage.termination.empty() ? "" : stage.termination + ": ") +
             stage.message + "\n";
    }
    if (stage.figures.empty()) continue;
    out += "  " + stage.name + ":";
    for (const auto& [name, value] : stage.figures) {
      out += " " + name + " " + Format("%.6g", value);
    }
    out += "\n";
  }
  out +=
      "\n  rank  role    peak RSS      sent        received    local CPU [s]  "
      "waiting [s]\n";
  for (const proto::WorkerReport& rank : report.ranks) {
    char line[200];
    std::snprintf(line, sizeof(line),
                  "  %4d  %-6s  %-12s  %-10s  %-10s  %13.2f  %11.2f\n",
                  rank.rank, rank.rank == 0 ? "master" : "worker",
                  Megabytes(rank.peak_rss_bytes).c_str(),
                  Megabytes(rank.bytes_sent).c_str(),
                  Megabytes(rank.bytes_received).c_str(),
                  rank.local_update_cpu_seconds, rank.wait_seconds);
    out += line;
  }
  out += "  total time " + Format("%.2f s", report.total_time_s) + "\n";
  return out;
}

}  // namespace dpba
