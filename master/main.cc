// dpba_master: `mpirun -np N dpba_master config.yaml`. Rank 0 runs the
// master, every other rank the worker loop.
#include <iostream>

#include "common/util/logging.h"
#include "common/util/signals.h"
#include "master/master.h"
#include "proto/mpi_comm.h"
#include "worker/worker.h"

int main(int argc, char** argv) {
  try {
    dpba::proto::MpiEnvironment environment(&argc, &argv);
    dpba::proto::MpiCommunicator comm;
    dpba::InstallCheckpointSignal();
    if (comm.rank() == 0) {
      return dpba::RunMaster(argc, argv, comm);
    }
    dpba::SetupLogging("worker", comm.rank(), dpba::LoggingOptions{});
    return dpba::RunWorker(comm);
  } catch (const std::exception& e) {
    std::cerr << "dpba_master: fatal: " << e.what() << std::endl;
    return 1;
  }
}
