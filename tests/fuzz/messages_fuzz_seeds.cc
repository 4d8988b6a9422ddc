// Writes messages_fuzz's seed corpus into the folder given: one input per
// message, made from the proto tests' samples (tests/proto/samples.h) and
// fitted to what the receiver's checks accept, so that the fuzzer starts
// past them. Generated rather than kept as files, so that the seeds follow
// the protocol version.
#include <fstream>
#include <iostream>
#include <string>

#include "proto/communicator.h"
#include "tests/fuzz/messages_context.h"
#include "tests/proto/samples.h"

namespace dpba::fuzz {
namespace {

template <class Message>
void WriteSeed(const std::string& folder, const std::string& name,
               FuzzedMessage selector, const Message& message) {
  std::ofstream file(folder + "/" + name, std::ios::binary);
  file.put(static_cast<char>(selector));
  file << proto::Serialize(message);
}

// A setup a worker builds: every frame with an image, a camera small
// enough for the harness to build the local problem.
proto::ClusterSetup BuildableSetup() {
  proto::ClusterSetup setup = test_support::SampleClusterSetup(4, 6);
  ClusterScope& scope = setup.problem.scope;
  scope.frame_needs_image.assign(scope.frames.size(), true);
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    setup.image_names[k] = "images/" + std::to_string(k) + ".png";
  }
  setup.problem.data.camera =
      Camera(CameraModel::kPinhole, 48, 32, {40.0, 40.0, 23.5, 15.5}, {});
  setup.problem.data.patches.clear();
  return setup;
}

proto::IterationReply FittingReply() {
  proto::IterationReply reply = test_support::SampleIterationReply();
  for (size_t n = 0; n < reply.clusters.size(); ++n) {
    proto::ClusterReply& cluster = reply.clusters[n];
    cluster.cluster = kHeldClusters[n];
    cluster.consensus_frames.resize(kConsensusFrames[cluster.cluster].size());
    for (int64_t& i : cluster.partition_frames) i %= kNumFrames;
  }
  return reply;
}

}  // namespace
}  // namespace dpba::fuzz

int main(int argc, char** argv) {
  using namespace dpba;
  using fuzz::FuzzedMessage;
  if (argc != 2) {
    std::cerr << "usage: messages_fuzz_seeds FOLDER\n";
    return 2;
  }
  const std::string folder = argv[1];
  proto::ControlMessage control;
  control.command = proto::Command::kSolve;
  control.num_clusters = 2;
  control.restore = true;
  fuzz::WriteSeed(folder, "control", FuzzedMessage::kControl, control);
  proto::WorkerReport report;
  report.hostname = "node-7";
  report.error = "no memory";
  fuzz::WriteSeed(folder, "worker_report", FuzzedMessage::kWorkerReport,
                  report);
  fuzz::WriteSeed(folder, "cluster_setup", FuzzedMessage::kClusterSetup,
                  fuzz::BuildableSetup());
  fuzz::WriteSeed(folder, "iteration_command", FuzzedMessage::kIterationCommand,
                  test_support::SampleIterationCommand());
  fuzz::WriteSeed(folder, "iteration_reply", FuzzedMessage::kIterationReply,
                  fuzz::FittingReply());
  fuzz::WriteSeed(
      folder, "final_points", FuzzedMessage::kFinalPoints,
      test_support::SampleFittingFinalPoints(
          fuzz::kHeldClusters, fuzz::kOwnedPoints, fuzz::kNumFrames));
  fuzz::WriteSeed(folder, "image_file", FuzzedMessage::kImageFile,
                  test_support::SampleImageFile(24));
  proto::ClusterStates states;
  states.clusters.push_back(
      {2, 1, {test_support::SampleFrame(3)}, {0.5}, 1e-4});
  fuzz::WriteSeed(folder, "cluster_states", FuzzedMessage::kClusterStates,
                  states);
  fuzz::WriteSeed(folder, "observation_chunk", FuzzedMessage::kObservationChunk,
                  test_support::SampleObservationChunk(3));
  return 0;
}
