// The decomposition messages_fuzz checks replies and final points against,
// and how its inputs pick a message: shared with the seeds that
// messages_fuzz_seeds writes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dpba::fuzz {

// An input's first byte modulo 9.
enum class FuzzedMessage : uint8_t {
  kControl = 0,
  kWorkerReport = 1,
  kClusterSetup = 2,
  kIterationCommand = 3,
  kIterationReply = 4,
  kFinalPoints = 5,
  kImageFile = 6,
  kClusterStates = 7,
  kObservationChunk = 8,
};

// The worker holds clusters 0 and 2 of three, in a map of 4 frames and 6
// points.
inline const std::vector<int> kHeldClusters = {0, 2};
inline const std::vector<std::vector<int64_t>> kConsensusFrames = {
    {0, 1}, {}, {1, 3}};
inline const std::vector<size_t> kOwnedPoints = {3, 0, 2};
constexpr int64_t kNumPoints = 6;
constexpr int64_t kNumFrames = 4;

}  // namespace dpba::fuzz
