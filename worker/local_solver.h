// A worker's side of the distributed solver (Algorithm 1, docs/design.md
// "Distributed formulation" and "Messages"): the local updates of the
// clusters the master deals to it.
#pragma once

#include "proto/communicator.h"

namespace dpba {

// Throws std::invalid_argument naming the cluster and what in `setup` a
// worker cannot build a local problem from: a scope that does not describe
// the data (CheckClusterProblem), an image name missing or too many,
// settings that fail their Check(), or more pyramid levels than the camera
// has pixels for.
void CheckClusterSetup(const proto::ClusterSetup& setup);

// Receives `num_clusters` ClusterSetup messages, builds each cluster's local
// problem once (with `restore`, then sets the local states of the
// ClusterStates that follows), then answers every IterationCommand: kIterate
// with one IterationReply (the local update of each cluster, eq. 9),
// kCheckpoint with the clusters' local states (ClusterStates), kFinish with
// the owned points' inverse distances after the last gauge (FinalPoints),
// kAbort by returning. A failure is reported in the next reply instead of
// ending the exchange, so the master never waits for a message that does not
// come. Returns the time spent in the local updates and waiting for the master.
struct LocalSolverTimes {
  double local_update_cpu_seconds = 0.0;
  double local_update_wall_seconds = 0.0;
  double wait_seconds = 0.0;     // in receiving the master's commands
  int64_t num_observations = 0;  // residuals of the clusters held
};
LocalSolverTimes ServeLocalUpdates(proto::Communicator& comm, int num_clusters,
                                   bool restore);

}  // namespace dpba
