// The master's checks on what the workers send back (docs/design.md
// "Faults"): each returns what is wrong with a message, "" when nothing, so
// that the dpba stage fails naming the worker, the cluster and the field
// instead of reading out of range or writing a NaN to the outputs.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "proto/messages.h"

namespace dpba {

// What is wrong with the clusters of a worker's message (`what`, "the
// reply", "the final points" or "the checkpoint"): they must be exactly
// the clusters it holds (`held`, ascending).
template <class ClusterMessage>
std::string ClusterSetMismatch(const std::vector<ClusterMessage>& messages,
                               const std::vector<int>& held,
                               const std::string& what) {
  std::vector<int> received;
  for (const ClusterMessage& message : messages) {
    received.push_back(message.cluster);
  }
  std::sort(received.begin(), received.end());
  for (size_t n = 0; n < received.size(); ++n) {
    const std::string where = "cluster " + std::to_string(received[n]);
    if (!std::binary_search(held.begin(), held.end(), received[n])) {
      return where + ", which this worker does not hold, is in " + what;
    }
    if (n > 0 && received[n] == received[n - 1]) {
      return where + " appears twice in " + what;
    }
  }
  for (int l : held) {
    if (!std::binary_search(received.begin(), received.end(), l)) {
      return "cluster " + std::to_string(l) + " is missing from " + what;
    }
  }
  return "";
}

// What is wrong with a worker's reply to kIterate: it must hold exactly the
// worker's clusters, each with one finite value per consensus frame
// (`consensus_frames`, per cluster, whole-map indices), finite partition
// frames in [0, num_frames) and finite costs.
std::string ReplyMismatch(
    const proto::IterationReply& reply, const std::vector<int>& clusters,
    const std::vector<std::vector<int64_t>>& consensus_frames,
    int64_t num_frames);

// What is wrong with a worker's final points: exactly the worker's
// clusters, each with owned_points[l] points in [0, num_points), a finite
// positive inverse distance and an intensity for each, and finite partition
// frames in [0, num_frames).
std::string FinalPointsMismatch(const proto::FinalPoints& points,
                                const std::vector<int>& clusters,
                                const std::vector<size_t>& owned_points,
                                int64_t num_points, int64_t num_frames);

}  // namespace dpba
