// The pipeline on rank 0 (DESIGN.md "Data flow"): init, pgo (sec. 3.1),
// augment (sec. 3.2), cluster (sec. 3.3, with workers), pba (sec. 3.4), with
// their outputs.
#pragma once

#include "master/config.h"
#include "common/map/map.h"
#include "master/run_report.h"

namespace dpba {

// Runs the stages on `map` in place, writes trajectory_<stage>.tum,
// convergence.csv, points.ply, clusters.csv (with num_workers > 0) and the
// refined map into config.output, and appends one StageReport per stage to
// `report`.
void RunPipeline(const RunConfig& config, int num_workers, Map* map,
                 RunReport* report);

}  // namespace dpba
