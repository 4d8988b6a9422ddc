// SIGUSR1 asks a running dpba for a checkpoint and a stop at the end of its
// current outer iteration (docs/design.md "Checkpoints"): what a scheduler
// sends before a time limit (sbatch --signal=B:USR1@300, deploy/slurm_job.sh).
#pragma once

namespace dpba {

// Installs the SIGUSR1 handler (every rank: only the master acts on it; the
// default action would end a worker).
void InstallCheckpointSignal();

// True once after SIGUSR1 arrived (and clears the request).
bool TakeCheckpointRequest();

// Requests a checkpoint as SIGUSR1 does (for tests).
void RequestCheckpoint();

}  // namespace dpba
