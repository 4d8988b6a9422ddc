// Output files of a run besides the trajectories and metrics
// (MAP_FORMAT.md "Outputs of a run").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "common/map/map.h"

namespace dpba {

// Writes the landmarks in world coordinates as a binary PLY (x, y, z float;
// red, green, blue uchar), atomically. `cluster_of_point` (empty: one
// colour) gives each point's colour index.
void WritePointsPly(const std::string& path, const Map& map,
                    const std::vector<int>& cluster_of_point);

// convergence.csv: one row per LM or outer iteration. The file is rewritten
// atomically after every row, so an interrupted run keeps what it had.
class ConvergenceLog {
 public:
  struct Row {
    std::string stage;            // pba or dpba
    int iteration = 0;
    double wall_time_s = 0.0;     // since the stage started
    double global_cost = 0.0;     // eq. (1) at the global variables
    double local_cost = 0.0;      // sum of local costs; = global for pba
    std::optional<double> rho;    // the penalty base factor (dpba only)
    std::optional<double> ate;    // m, when the map has ground truth
  };

  explicit ConvergenceLog(std::string path);
  void Add(const Row& row);

 private:
  std::string path_;
  std::string text_;
};

}  // namespace dpba
