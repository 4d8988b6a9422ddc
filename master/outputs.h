// Output files of a run besides the trajectories and metrics
// (docs/map_format.md "Outputs of a run"), and the staging that keeps a
// failed run from touching the outputs of an earlier one.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/map/map.h"

namespace dpba {

// A run's outputs are written into <output>/.running and moved into
// <output> only when the run succeeds (Commit), file by file, the refined
// map/ as a whole. A failed run (Abandon) leaves the earlier outputs as they
// were and its own in <output>/failed_run.
class RunOutputs {
 public:
  // Creates <output> if needed and an empty staging folder in it (a
  // leftover from a killed run is removed). Throws InputError naming it.
  explicit RunOutputs(std::string output);

  const std::string& staging() const { return staging_; }
  // The staging folder of runs into `output` (a killed run leaves it).
  static std::string StagingOf(const std::string& output);
  // The staged path of an output, e.g. Path("metrics.json").
  std::string Path(const std::string& name) const;

  void Commit();
  // Returns the folder the failed run's outputs went to.
  std::string Abandon();

 private:
  std::string output_;
  std::string staging_;
};

using Rgb = std::array<uint8_t, 3>;

// Grey levels (0..255, clamped) as colours.
std::vector<Rgb> GreyColours(const std::vector<double>& intensity_of_point);
// A distinct colour per cluster index (cycled).
std::vector<Rgb> ClusterColours(const std::vector<int>& cluster_of_point);

// Writes the landmarks in world coordinates as a binary PLY (x, y, z float;
// red, green, blue uchar), atomically; points whose host pixel cannot be
// unprojected are left out. `colour_of_point` has one entry per map point.
void WritePointsPly(const std::string& path, const Map& map,
                    const std::vector<Rgb>& colour_of_point);

// convergence.csv: one row per LM or outer iteration. The file is rewritten
// atomically after every row, so an interrupted run keeps what it had.
class ConvergenceLog {
 public:
  struct Row {
    std::string stage;  // pba or dpba
    int iteration = 0;
    double wall_time_s = 0.0;   // since the stage started
    double global_cost = 0.0;   // eq. (1) at the global variables
    double local_cost = 0.0;    // sum of local costs; = global for pba
    std::optional<double> rho;  // the penalty base factor (dpba only)
    std::optional<double> ate;  // m, when the map has ground truth
    // CPU seconds to this iteration: pba's process CPU; dpba's time to
    // solution (the slowest worker's local updates plus the consensus,
    // summed over the outer iterations).
    double cpu_time_s = 0.0;
    // dpba only: over the clusters, LM iterations and successful steps of
    // the local updates, the clusters without a successful step, and the
    // consensus residual (ComputeConsensusResidual).
    std::optional<int> local_iterations;
    std::optional<int> successful_local_steps;
    std::optional<int> clusters_without_step;
    std::optional<double> consensus_rotation;
    std::optional<double> consensus_translation_m;
  };

  explicit ConvergenceLog(std::string path);
  void Add(const Row& row);

 private:
  std::string path_;
  std::string text_;
};

}  // namespace dpba
