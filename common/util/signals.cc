#include "common/util/signals.h"

#include <atomic>
#include <csignal>

namespace dpba {
namespace {

std::atomic<bool> checkpoint_requested{false};

extern "C" void OnCheckpointSignal(int) { checkpoint_requested = true; }

}  // namespace

void InstallCheckpointSignal() { std::signal(SIGUSR1, OnCheckpointSignal); }

bool TakeCheckpointRequest() { return checkpoint_requested.exchange(false); }

void RequestCheckpoint() { checkpoint_requested = true; }

}  // namespace dpba
