// The pipeline on rank 0 (docs/design.md "Data flow"): init, pgo (sec. 3.1),
// augment (sec. 3.2), cluster (sec. 3.3, with workers), pba (sec. 3.4), with
// their outputs.
#pragma once

#include <stdexcept>
#include <string>

#include "common/map/map.h"
#include "master/config.h"
#include "master/dpba.h"
#include "master/run_report.h"
#include "proto/communicator.h"

namespace dpba {

// A stage that could not produce a usable result; the run ends with it.
class StageFailure : public std::runtime_error {
 public:
  StageFailure(std::string stage, const std::string& message)
      : std::runtime_error(stage + " failed: " + message),
        stage_(std::move(stage)) {}
  const std::string& stage() const { return stage_; }

 private:
  std::string stage_;
};

// Runs the stages on `map` in place, writes trajectory_<stage>.tum,
// convergence.csv, points.ply, clusters.csv (with num_workers > 0) and the
// refined map (with the stages applied recorded in its provenance.yaml)
// into `output_dir`, and appends one StageReport per stage to `report`. A
// stage the map's provenance says was applied already (pgo, augment) is
// skipped with a message. Throws StageFailure when a stage fails; its
// report, marked failed, is then the last in report->stages.
// The solver is dpba on the workers of `comm` or pba on rank 0 (config
// key `solver`); dpba writes its checkpoints into `output_dir` and, with
// `resume`, continues from that one (docs/design.md "Checkpoints").
void RunPipeline(const RunConfig& config, const std::string& output_dir,
                 int num_workers, Map* map, RunReport* report,
                 proto::Communicator* comm = nullptr,
                 const DpbaCheckpoint* resume = nullptr);

}  // namespace dpba
