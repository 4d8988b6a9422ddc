#include "master/worker_messages.h"

#include <cmath>

namespace dpba {
namespace {

// A NaN or an infinity from a local update never reaches the state.
std::string NotFinite(const std::string& where, int64_t frame) {
  return where + ": frame " + std::to_string(frame) +
         " is not finite after the local update";
}

// What is wrong with a cluster's partition frames (whole-map indices) and
// their values.
std::string PartitionFramesMismatch(const std::string& where,
                                    const std::vector<int64_t>& frames,
                                    const std::vector<FrameParameters>& values,
                                    int64_t num_frames) {
  if (values.size() != frames.size()) {
    return where + ": " + std::to_string(values.size()) + " values for " +
           std::to_string(frames.size()) + " partition frames";
  }
  for (size_t n = 0; n < frames.size(); ++n) {
    if (frames[n] < 0 || frames[n] >= num_frames) {
      return where + ": partition frame " + std::to_string(frames[n]) +
             " out of range";
    }
    if (!IsFinite(values[n])) return NotFinite(where, frames[n]);
  }
  return "";
}

}  // namespace

std::string ReplyMismatch(
    const proto::IterationReply& reply, const std::vector<int>& clusters,
    const std::vector<std::vector<int64_t>>& consensus_frames,
    int64_t num_frames) {
  const std::string mismatch =
      ClusterSetMismatch(reply.clusters, clusters, "the reply");
  if (!mismatch.empty()) return mismatch;
  for (const proto::ClusterReply& cluster : reply.clusters) {
    const std::string where = "cluster " + std::to_string(cluster.cluster);
    const std::vector<int64_t>& expected = consensus_frames.at(cluster.cluster);
    if (cluster.consensus_frames.size() != expected.size()) {
      return where + ": " + std::to_string(cluster.consensus_frames.size()) +
             " consensus frames in the reply, " +
             std::to_string(expected.size()) + " in the setup";
    }
    const std::string partition =
        PartitionFramesMismatch(where, cluster.partition_frames,
                                cluster.partition_frame_values, num_frames);
    if (!partition.empty()) return partition;
    for (size_t k = 0; k < expected.size(); ++k) {
      if (!IsFinite(cluster.consensus_frames[k])) {
        return NotFinite(where, expected[k]);
      }
    }
    if (!std::isfinite(cluster.global_cost_share) ||
        !std::isfinite(cluster.local_cost)) {
      return where + ": its cost is not finite";
    }
  }
  return "";
}

std::string FinalPointsMismatch(const proto::FinalPoints& points,
                                const std::vector<int>& clusters,
                                const std::vector<size_t>& owned_points,
                                int64_t num_points, int64_t num_frames) {
  const std::string mismatch =
      ClusterSetMismatch(points.clusters, clusters, "the final points");
  if (!mismatch.empty()) return mismatch;
  for (const proto::ClusterPoints& cluster : points.clusters) {
    const std::string where = "cluster " + std::to_string(cluster.cluster);
    const size_t owned = owned_points.at(cluster.cluster);
    if (cluster.points.size() != owned || cluster.inv_dist.size() != owned ||
        cluster.host_intensity.size() != owned) {
      return where + " sent " + std::to_string(cluster.points.size()) +
             " points, " + std::to_string(cluster.inv_dist.size()) +
             " inverse distances and " +
             std::to_string(cluster.host_intensity.size()) +
             " intensities for the " + std::to_string(owned) +
             " points it owns";
    }
    for (size_t n = 0; n < owned; ++n) {
      const int64_t q = cluster.points[n];
      if (q < 0 || q >= num_points) {
        return where + ": final point " + std::to_string(q) + " out of range";
      }
      if (!(std::isfinite(cluster.inv_dist[n]) && cluster.inv_dist[n] > 0.0) ||
          !std::isfinite(cluster.host_intensity[n])) {
        return where + ": point " + std::to_string(q) +
               " has no finite positive inverse distance or intensity after "
               "the refit";
      }
    }
    const std::string partition =
        PartitionFramesMismatch(where, cluster.partition_frames,
                                cluster.partition_frame_values, num_frames);
    if (!partition.empty()) return partition;
    if (!std::isfinite(cluster.global_cost_share)) {
      return where + ": its final cost is not finite";
    }
  }
  return "";
}

}  // namespace dpba
