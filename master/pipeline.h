// The central pipeline on rank 0 (DESIGN.md "Data flow"): init, pgo
// (sec. 3.1), augment (sec. 3.2), pba (sec. 3.4), with their outputs.
#pragma once

#include "common/config.h"
#include "common/map.h"
#include "master/run_report.h"

namespace dpba {

// Runs the stages on `map` in place, writes trajectory_<stage>.tum,
// convergence.csv, points.ply and the refined map into config.output, and
// appends one StageReport per stage to `report`.
void RunCentralPipeline(const RunConfig& config, Map* map, RunReport* report);

}  // namespace dpba
