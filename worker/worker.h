// The worker loop of ranks above 0 (docs/design.md "Data flow").
#pragma once

#include "proto/mpi_comm.h"

namespace dpba {

// Serves the master until it says finish (exit code 0) or abort (1). A
// failure on the worker is reported to the master before returning 1.
int RunWorker(proto::Communicator& comm);

}  // namespace dpba
