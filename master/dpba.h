// The master's side of the distributed solver, dpba (Algorithm 1, sec. 4.2,
// suppl. B; docs/design.md "Distributed formulation" and "Messages"): it
// deals the clusters to the workers, sends each only its cluster problems
// and their images, and runs the consensus between their local updates.
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/map/map.h"
#include "common/map/map_spill.h"
#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/partition/local_update.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "proto/communicator.h"

namespace dpba {

// Config section `dpba`; the defaults are Table 4.
struct DpbaOptions {
  // N_max^outer, >= 1 (Table 4: 250; docs/design.md "Convergence").
  int max_outer_iterations = 60;
  // Stop a level when the global cost fell by less than this, relative, per
  // outer iteration on average over the last tolerance_window iterations
  // at that level; 0: run all max_outer_iterations.
  double function_tolerance = 1e-5;
  int tolerance_window = 10;  // >= 1
  // With pba.pyramid.levels > 1: outer iterations on each level coarser than
  // the full one, >= 1 (the full level runs max_outer_iterations); a level
  // also ends on function_tolerance.
  int coarse_outer_iterations = 20;
  // Write a checkpoint every this many outer iterations, >= 0; 0: never
  // (docs/design.md "Checkpoints").
  int checkpoint_every = 10;
  ConsensusOptions consensus;
  LocalUpdateOptions local;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_outer_iterations", &max_outer_iterations,
      "outer iterations of Algorithm 1 at full resolution (Table 4: 250), "
      ">= 1");
    v("function_tolerance", &function_tolerance,
      "mean relative decrease of the global cost per outer iteration over "
      "the last tolerance_window ones that ends a level, >= 0 (0: never)");
    v("tolerance_window", &tolerance_window,
      "outer iterations function_tolerance averages over, >= 1");
    v("coarse_outer_iterations", &coarse_outer_iterations,
      "outer iterations on each image pyramid level coarser than the full "
      "one (pba.pyramid.levels), >= 1");
    v("checkpoint_every", &checkpoint_every,
      "outer iterations between checkpoints that dpba_master --resume "
      "continues from, >= 0 (0: none)");
    v("consensus", &consensus, "the global and gauge updates (eq. 10-37)");
    v("local", &local, "the workers' local updates (eq. 9)");
  }
  bool Check(std::string* why) const;
};

// One outer iteration as the master saw it.
struct DpbaIterationRecord {
  int iteration = 0;  // 1-based
  int level = 0;      // the pyramid level of its local updates (0: full)
  // Eq. (1) at the globals after this iteration, at the level of the next
  // iteration (the final cost at full resolution).
  double global_cost = 0.0;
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
  // Over the clusters' local updates: LM iterations, successful steps, and
  // the clusters that made no successful step.
  int local_iterations = 0;
  int successful_local_steps = 0;
  int clusters_without_step = 0;
  // The copies' distance from the new globals (ComputeConsensusResidual).
  ConsensusResidual consensus_residual;
  // ATE RMSE at this iteration's globals [m], when the callback measures it.
  std::optional<double> ate_rmse;
};

struct DpbaResult {
  std::vector<DpbaIterationRecord> iterations;
  // Eq. (1) at the input state, at the first level (the coarsest).
  double initial_global_cost = 0.0;
  double final_global_cost = 0.0;  // at the final globals
  double final_local_cost = 0.0;
  // Grey level at each point's host pixel (from the workers), for points.ply.
  std::vector<double> host_intensity;
  int num_clusters = 0;
  int num_scale_fallbacks = 0;
  int num_degenerate_clusters = 0;
  double kappa = 0.0;
  // The master's peak RSS (bytes) in setup, outer_loop and finish, each
  // from its start (ResetPeakRss).
  std::vector<std::pair<std::string, int64_t>> peak_rss;
};

// What a bit-identical continuation of dpba after an outer iteration needs
// (docs/design.md "Checkpoints"): the master's state and every cluster's
// local state, with the records so far.
struct DpbaCheckpoint {
  int next_iteration = 0;  // 0-based k of the next outer iteration
  // The coarse-to-fine schedule and the stopping rule's costs.
  int level = 0;
  int iterations_at_level = 0;
  bool level_converged = false;
  std::vector<double> level_costs;
  double initial_global_cost = 0.0;
  int num_scale_fallbacks = 0;
  std::vector<FrameParameters> state;  // every frame's global state
  std::vector<Gauge> gauges;           // per cluster
  std::vector<std::vector<CopyDual>> duals;
  std::vector<proto::ClusterState> clusters;  // per cluster, in order
  // The records so far; the last one's global cost arrives after resuming.
  std::vector<DpbaIterationRecord> iterations;
};

// Thrown by RunDpba after the checkpoint that SIGUSR1 asked for
// (common/util/signals.h); the workers are back in their control loop.
class DpbaStopped : public std::runtime_error {
 public:
  explicit DpbaStopped(int iteration)
      : std::runtime_error("stopped after the checkpoint of outer iteration " +
                           std::to_string(iteration) + " on SIGUSR1"),
        iteration(iteration) {}
  int iteration;
};

// Called after every outer iteration with its record and the map at the
// current globals (frames; points keep their input values until the end,
// and are not in the map at all while they wait in a spill file, that is
// for every record but the last, completed at the finish), before the
// iteration is logged; it may set record->ate_rmse.
using DpbaIterationCallback =
    std::function<void(DpbaIterationRecord* record, const Map& map)>;

// Runs dpba on `map` with the workers of `comm` (ranks 1..size-1; cluster l
// goes to rank 1 + l % workers), its host frames partitioned as
// `decomposition` says (Decompose of `data`, the map's MakeMapProblemData,
// eq. 4-6), and writes the refined frames and points back into `map`. After
// the setup the master keeps of the map's problem only the frames' state,
// the copies of each frame and the consensus lists (docs/design.md "Master
// memory"). With pyramid_levels > 1 the outer iterations run coarse to
// fine as pba's (docs/design.md "Coarse to fine"): coarse_outer_iterations
// on each coarser level, coarsest first, then the full level; the penalty
// schedule and the consensus go on across a level change. Throws
// std::runtime_error naming the rank when a worker fails; the workers are
// then back in their control loop.
//
// Every options.checkpoint_every outer iterations it gathers a checkpoint
// and hands it to `on_checkpoint`; after SIGUSR1 it does so at the end of
// the current outer iteration and throws DpbaStopped. With `resume` it
// continues from that checkpoint instead of the start: the decomposition must
// be the one it was made with (same clusters; the number of workers may
// differ), and the result equals the uninterrupted run's; the restored records
// are passed to on_iteration again, in order, with their ATE as recorded.
//
// When the map's points and observations wait in `spilled` (spilled once
// `data` was made, SpilledMapStructure), they are read back before the
// finish; until then the master holds no more of the map than its frames.
using DpbaCheckpointCallback = std::function<void(const DpbaCheckpoint&)>;
DpbaResult RunDpba(const DpbaOptions& options,
                   const PhotometricOptions& photometric_options,
                   PhotometricProblemData data, Decomposition decomposition,
                   int pyramid_levels, Map* map, proto::Communicator& comm,
                   const DpbaIterationCallback& on_iteration = {},
                   const DpbaCheckpoint* resume = nullptr,
                   const DpbaCheckpointCallback& on_checkpoint = {},
                   SpilledMapStructure* spilled = nullptr);

}  // namespace dpba
