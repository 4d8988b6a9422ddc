// The master's side of the distributed solver, dpba (Algorithm 1, sec. 4.2,
// suppl. B; docs/design.md "Distributed formulation" and "Messages"): it
// deals the clusters to the workers, sends each only its cluster problems
// and their images, and runs the consensus between their local updates.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/map/map.h"
#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/partition/local_update.h"
#include "common/photometric/photometric_residual.h"
#include "proto/mpi_comm.h"

namespace dpba {

// Config section `dpba`; the defaults are Table 4.
struct DpbaOptions {
  int max_outer_iterations = 250;  // N_max^outer, >= 1
  // Stop when the global cost changes by less than this, relative, between
  // outer iterations; 0: run all max_outer_iterations.
  double function_tolerance = 0.0;
  ConsensusOptions consensus;
  LocalUpdateOptions local;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_outer_iterations", &max_outer_iterations,
      "outer iterations of Algorithm 1 (Table 4: 250), >= 1");
    v("function_tolerance", &function_tolerance,
      "relative change of the global cost between outer iterations that "
      "stops dpba, >= 0 (0: never)");
    v("consensus", &consensus, "the global and gauge updates (eq. 10-37)");
    v("local", &local, "the workers' local updates (eq. 9)");
  }
  bool Check(std::string* why) const;
};

// One outer iteration as the master saw it.
struct DpbaIterationRecord {
  int iteration = 0;         // 1-based
  double global_cost = 0.0;  // eq. (1) at the globals after this iteration
  double local_cost = 0.0;  // Σ_l Σ w F after the local updates (eq. 7 w/o P)
  double rho_rotation = 0.0;
  double time_seconds = 0.0;  // since the solve started
  // The slowest worker's local update (CPU seconds; ranks share cores) and
  // the master's consensus, wall seconds.
  double slowest_local_cpu_seconds = 0.0;
  double consensus_seconds = 0.0;
  // All local updates' wall time and Ceres' preprocessing within it.
  double local_wall_seconds = 0.0;
  double preprocessor_seconds = 0.0;
  int num_scale_fallbacks = 0;
  // ATE RMSE at this iteration's globals [m], when the callback measures it.
  std::optional<double> ate_rmse;
};

struct DpbaResult {
  std::vector<DpbaIterationRecord> iterations;
  double initial_global_cost = 0.0;  // eq. (1) at the input state
  double final_global_cost = 0.0;    // at the final globals
  double final_local_cost = 0.0;
  // Grey level at each point's host pixel (from the workers), for points.ply.
  std::vector<double> host_intensity;
  int num_clusters = 0;
  int num_scale_fallbacks = 0;
  int num_degenerate_clusters = 0;
  double kappa = 0.0;
};

// Called after every outer iteration with its record and the map at the
// current globals (frames; points keep their input values until the end),
// before the iteration is logged; it may set record->ate_rmse.
using DpbaIterationCallback =
    std::function<void(DpbaIterationRecord* record, const Map& map)>;

// Runs dpba on `map` (frames of cluster cluster_of_frame[i]) with the
// workers of `comm` (ranks 1..size-1; cluster l goes to rank 1 + l % workers)
// and writes the refined frames and points back into `map`. Throws
// std::runtime_error naming the rank when a worker fails; the workers are
// then back in their control loop.
DpbaResult RunDpba(const DpbaOptions& options,
                   const PhotometricOptions& photometric_options,
                   const std::vector<int>& cluster_of_frame, int num_clusters,
                   Map* map, proto::Communicator& comm,
                   const DpbaIterationCallback& on_iteration = {});

}  // namespace dpba
