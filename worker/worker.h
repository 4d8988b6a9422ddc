// The worker loop of ranks above 0 (docs/design.md "Data flow").
#pragma once

#include "proto/communicator.h"

namespace dpba {

// Serves the master until it says finish (exit code 0) or abort (1). A
// failure on the worker is reported to the master before returning 1.
// Logging is set up by the caller (and again on the master's kConfigure).
int RunWorker(proto::Communicator& comm);

}  // namespace dpba
