#include "proto/messages.h"

namespace dpba::proto {

std::string ToString(Tag tag) {
  switch (tag) {
    case Tag::kControl:
      return "control";
    case Tag::kWorkerReport:
      return "worker_report";
    case Tag::kClusterSetup:
      return "cluster_setup";
    case Tag::kIterationCommand:
      return "iteration_command";
    case Tag::kIterationReply:
      return "iteration_reply";
    case Tag::kFinalPoints:
      return "final_points";
    case Tag::kImageFile:
      return "image_file";
    case Tag::kClusterState:
      return "cluster_state";
    case Tag::kObservationChunk:
      return "observation_chunk";
  }
  return "unknown";
}

}  // namespace dpba::proto
