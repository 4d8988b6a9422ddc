// The message decoders (docs/design.md "Messages") and what each receiver
// checks next: the first byte picks the message, the rest is its payload.
// A worker's setup goes through CheckClusterSetup and, when its camera and
// scope are small, into the local problem a worker builds from it (on blank
// images); a worker's reply and final points through the master's checks,
// against a fixed decomposition (clusters 0 and 2 held). A CommError or a
// std::invalid_argument is the expected answer to a bad payload; anything
// else, or a crash, is a finding.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/partition/local_update.h"
#include "common/photometric/map_problem.h"
#include "master/worker_messages.h"
#include "proto/communicator.h"
#include "tests/fuzz/messages_context.h"
#include "worker/local_solver.h"

namespace dpba {
namespace {

// Builds the local problem of a small setup as a worker does (host patches,
// LocalUpdate), on blank images; larger setups stop at the checks.
void BuildLocalProblem(proto::ClusterSetup setup) {
  const Camera& camera = setup.problem.data.camera;
  const ClusterScope& scope = setup.problem.scope;
  if (static_cast<int64_t>(camera.width()) * camera.height() > 64 * 64 ||
      scope.frames.size() > 16 || scope.observations.size() > 256) {
    return;
  }
  std::vector<Image> images(scope.frames.size());
  for (size_t k = 0; k < images.size(); ++k) {
    if (scope.frame_needs_image[k]) {
      images[k] = Image(cv::Mat(camera.height(), camera.width(), CV_8U,
                                cv::Scalar(static_cast<double>(16 * k % 256))));
    }
  }
  PhotometricProblemData& data = setup.problem.data;
  if (!data.host_pixels.empty()) {
    data.patches = MakeHostPatches(camera, ImagePointers(images),
                                   data.point_hosts, data.host_pixels);
  }
  LocalUpdate update(std::move(setup.problem), ImagePointers(images),
                     setup.settings.photometric, setup.settings.local);
  update.GetOwnedPoints();
}

void Decode(uint8_t selector, const std::string& payload) {
  constexpr int kSource = 1;
  using fuzz::FuzzedMessage;
  using proto::DecodeMessage;
  using proto::Tag;
  switch (static_cast<FuzzedMessage>(selector % 9)) {
    case FuzzedMessage::kControl:
      DecodeMessage<proto::ControlMessage>(payload, kSource, Tag::kControl);
      break;
    case FuzzedMessage::kWorkerReport:
      DecodeMessage<proto::WorkerReport>(payload, kSource, Tag::kWorkerReport);
      break;
    case FuzzedMessage::kClusterSetup: {
      proto::ClusterSetup setup = DecodeMessage<proto::ClusterSetup>(
          payload, kSource, Tag::kClusterSetup);
      CheckClusterSetup(setup);
      BuildLocalProblem(std::move(setup));
      break;
    }
    case FuzzedMessage::kIterationCommand:
      DecodeMessage<proto::IterationCommand>(payload, kSource,
                                             Tag::kIterationCommand);
      break;
    case FuzzedMessage::kIterationReply:
      ReplyMismatch(DecodeMessage<proto::IterationReply>(payload, kSource,
                                                         Tag::kIterationReply),
                    fuzz::kHeldClusters, fuzz::kConsensusFrames,
                    fuzz::kNumFrames);
      break;
    case FuzzedMessage::kFinalPoints:
      FinalPointsMismatch(DecodeMessage<proto::FinalPoints>(payload, kSource,
                                                            Tag::kFinalPoints),
                          fuzz::kHeldClusters, fuzz::kOwnedPoints,
                          fuzz::kNumPoints, fuzz::kNumFrames);
      break;
    case FuzzedMessage::kImageFile:
      DecodeMessage<proto::ImageFile>(payload, kSource, Tag::kImageFile);
      break;
    case FuzzedMessage::kClusterStates:
      DecodeMessage<proto::ClusterStates>(payload, kSource, Tag::kClusterState);
      break;
    case FuzzedMessage::kObservationChunk:
      DecodeMessage<proto::ObservationChunk>(payload, kSource,
                                             Tag::kObservationChunk);
      break;
  }
}

}  // namespace
}  // namespace dpba

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  std::string payload(reinterpret_cast<const char*>(data) + 1, size - 1);
  // The payload's version is taken as the current one, so that an input
  // (a seed, a regression) reaches the message's body across version
  // changes; the version check itself is messages_test's.
  if (payload.size() >= sizeof(uint32_t)) {
    const uint32_t version = dpba::proto::kProtocolVersion;
    std::memcpy(payload.data(), &version, sizeof(version));
  }
  try {
    dpba::Decode(data[0], payload);
  } catch (const dpba::proto::CommError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not a CommError or invalid_argument: %s\n", e.what());
    std::abort();
  }
  return 0;
}
