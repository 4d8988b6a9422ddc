// Rank-0 orchestration of a run (DESIGN.md "Data flow").
#pragma once

#include <string>
#include <vector>

#include "proto/mpi_comm.h"

namespace dpba {

// Runs `dpba_master <args>` on rank 0. Returns the process exit code: 0 on
// success, 1 on bad input or a failed run, 2 on a usage error. Every worker
// is told to finish or to abort before this returns.
int RunMaster(const std::vector<std::string>& args, proto::Communicator& comm);

}  // namespace dpba
