// Rank-0 orchestration of a run (docs/design.md "Data flow").
#pragma once

#include <string>
#include <vector>

#include "proto/communicator.h"

namespace dpba {

// Runs `dpba_master CONFIG [--set key=value ...] [--print-config] [--help]`
// on rank 0. Returns the process exit code (common/util/cli.h): 0 on
// success, 1 on bad input or a failed run, 2 on a usage error. Every worker
// is told to finish or to abort before this returns.
int RunMaster(int argc, char** argv, proto::Communicator& comm);

}  // namespace dpba
