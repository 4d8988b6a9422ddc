#include "proto/messages.h"

#include <gtest/gtest.h>

#include "proto/communicator.h"
#include "tests/proto/samples.h"

namespace dpba::proto {
namespace {

TEST(ControlMessage, RoundTrip) {
  ControlMessage message;
  message.version = kProtocolVersion + 1;  // carried, not defaulted
  message.command = Command::kAbort;
  message.reason = "map.yaml:3: field 'format': expected dpba-map";
  const ControlMessage copy = Deserialize<ControlMessage>(Serialize(message));
  EXPECT_EQ(copy.version, kProtocolVersion + 1);
  EXPECT_EQ(copy.command, Command::kAbort);
  EXPECT_EQ(copy.reason, message.reason);
}

TEST(ControlMessage, ConfigureCarriesTheLogLevel) {
  ControlMessage message;
  message.command = Command::kConfigure;
  message.log_level = "debug";
  const ControlMessage copy = Deserialize<ControlMessage>(Serialize(message));
  EXPECT_EQ(copy.command, Command::kConfigure);
  EXPECT_EQ(copy.log_level, "debug");
}

TEST(WorkerReport, RoundTrip) {
  WorkerReport report;
  report.version = kProtocolVersion + 1;  // carried, not defaulted
  report.rank = 4;
  report.hostname = "node07";
  report.peak_rss_bytes = int64_t{5} << 33;
  report.bytes_sent = 123456789012;
  report.bytes_received = 42;
  report.local_update_cpu_seconds = 12.5;
  report.local_update_wall_seconds = 13.25;
  report.wait_seconds = 0.75;
  report.num_observations = int64_t{3} << 31;
  report.error = "out of memory";
  const WorkerReport copy = Deserialize<WorkerReport>(Serialize(report));
  EXPECT_EQ(copy.version, kProtocolVersion + 1);
  EXPECT_EQ(copy.rank, 4);
  EXPECT_EQ(copy.hostname, "node07");
  EXPECT_EQ(copy.peak_rss_bytes, report.peak_rss_bytes);
  EXPECT_EQ(copy.bytes_sent, report.bytes_sent);
  EXPECT_EQ(copy.bytes_received, 42);
  EXPECT_EQ(copy.local_update_cpu_seconds, 12.5);
  EXPECT_EQ(copy.local_update_wall_seconds, 13.25);
  EXPECT_EQ(copy.wait_seconds, 0.75);
  EXPECT_EQ(copy.num_observations, report.num_observations);
  EXPECT_EQ(copy.error, "out of memory");
}

using test_support::ExpectSame;

// Every message's version is carried, not defaulted: round trips start from
// another one.
template <class Message>
Message WithOtherVersion(Message message) {
  message.version = kProtocolVersion + 1;
  return message;
}

TEST(ClusterSetup, RoundTrip) {
  const ClusterSetup setup =
      WithOtherVersion(test_support::SampleClusterSetup(6, 9));
  ExpectSame(setup, Deserialize<ClusterSetup>(Serialize(setup)));
  EXPECT_EQ(setup.cluster(), setup.problem.scope.cluster);
}

TEST(ClusterSetup, DefaultRoundTrip) {
  const ClusterSetup empty;
  ExpectSame(empty, Deserialize<ClusterSetup>(Serialize(empty)));
}

TEST(LocalSolveSettings, RoundTripsEveryOptionField) {
  const LocalSolveSettings settings = test_support::SampleLocalSolveSettings();
  ExpectSame(settings, Deserialize<LocalSolveSettings>(Serialize(settings)));
}

// Enums cross the wire as their names; one the receiver does not know
// fails the load naming the key.
TEST(LocalSolveSettings, UnknownEnumNameFailsTheLoad) {
  std::string bytes = Serialize(test_support::SampleLocalSolveSettings());
  const size_t at = bytes.find("ceres");
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, 5, "xeres");
  try {
    Deserialize<LocalSolveSettings>(bytes);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "solver: unknown value 'xeres'");
  }
}

TEST(ImageFile, RoundTrip) {
  const ImageFile image = WithOtherVersion(test_support::SampleImageFile(700));
  ExpectSame(image, Deserialize<ImageFile>(Serialize(image)));
}

TEST(ObservationChunk, RoundTrip) {
  const ObservationChunk chunk =
      WithOtherVersion(test_support::SampleObservationChunk(5));
  ExpectSame(chunk, Deserialize<ObservationChunk>(Serialize(chunk)));
}

TEST(IterationCommand, RoundTrip) {
  const IterationCommand command =
      WithOtherVersion(test_support::SampleIterationCommand());
  ExpectSame(command, Deserialize<IterationCommand>(Serialize(command)));
}

TEST(IterationCommand, CarriesEveryAction) {
  for (IterationAction action :
       {IterationAction::kIterate, IterationAction::kFinish,
        IterationAction::kAbort}) {
    IterationCommand command;
    command.action = action;
    EXPECT_EQ(Deserialize<IterationCommand>(Serialize(command)).action, action);
  }
}

TEST(IterationReply, RoundTrip) {
  const IterationReply reply =
      WithOtherVersion(test_support::SampleIterationReply());
  ExpectSame(reply, Deserialize<IterationReply>(Serialize(reply)));
}

TEST(FinalPoints, RoundTrip) {
  const FinalPoints final_points =
      WithOtherVersion(test_support::SampleFinalPoints());
  ExpectSame(final_points, Deserialize<FinalPoints>(Serialize(final_points)));
}

TEST(Deserialize, TruncatedPayloadThrows) {
  WorkerReport report;
  report.hostname = "a-rather-long-host-name";
  std::string bytes = Serialize(report);
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW(Deserialize<WorkerReport>(bytes), cereal::Exception);
}

// The CommError that `decode` throws; fails the test when it throws none.
template <class Decode>
std::string CommErrorOf(const Decode& decode) {
  try {
    decode();
  } catch (const CommError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no CommError";
  return "";
}

TEST(Tag, NamesEveryTag) {
  EXPECT_EQ(ToString(Tag::kControl), "control");
  EXPECT_EQ(ToString(Tag::kWorkerReport), "worker_report");
  EXPECT_EQ(ToString(Tag::kClusterSetup), "cluster_setup");
  EXPECT_EQ(ToString(Tag::kIterationCommand), "iteration_command");
  EXPECT_EQ(ToString(Tag::kIterationReply), "iteration_reply");
  EXPECT_EQ(ToString(Tag::kFinalPoints), "final_points");
  EXPECT_EQ(ToString(Tag::kImageFile), "image_file");
  EXPECT_EQ(ToString(Tag::kClusterState), "cluster_state");
  EXPECT_EQ(ToString(Tag::kObservationChunk), "observation_chunk");
  EXPECT_EQ(ToString(static_cast<Tag>(99)), "unknown");
  EXPECT_EQ(DescribeOrigin(3, Tag::kWorkerReport),
            "worker_report message (tag 2) from rank 3");
}

TEST(CheckProtocolVersion, NamesTagRankAndBothVersions) {
  EXPECT_NO_THROW(CheckProtocolVersion(kProtocolVersion, 1, Tag::kControl));
  const std::string error = CommErrorOf(
      [] { CheckProtocolVersion(kProtocolVersion + 5, 4, Tag::kControl); });
  EXPECT_NE(error.find("control message (tag 1) from rank 4"),
            std::string::npos)
      << error;
  EXPECT_NE(
      error.find("protocol version " + std::to_string(kProtocolVersion + 5) +
                 ", expected " + std::to_string(kProtocolVersion)),
      std::string::npos)
      << error;
}

TEST(DecodeMessage, RoundTrip) {
  const ClusterSetup setup = test_support::SampleClusterSetup(4, 6);
  ExpectSame(setup, DecodeMessage<ClusterSetup>(Serialize(setup), 1,
                                                Tag::kClusterSetup));
}

TEST(DecodeMessage, ReportsAnotherVersionBeforeItsLayout) {
  ControlMessage message;
  message.version = kProtocolVersion + 1;
  // A later version may carry anything after its version.
  const std::string payload = Serialize(message).substr(0, 5);
  const std::string error = CommErrorOf(
      [&] { DecodeMessage<ControlMessage>(payload, 1, Tag::kControl); });
  EXPECT_NE(error.find("control message (tag 1) from rank 1"),
            std::string::npos)
      << error;
  EXPECT_NE(
      error.find("protocol version " + std::to_string(kProtocolVersion + 1)),
      std::string::npos)
      << error;
}

TEST(DecodeMessage, NamesATruncatedPayloadAndItsSize) {
  WorkerReport report;
  report.hostname = "a-rather-long-host-name";
  std::string payload = Serialize(report);
  payload.resize(payload.size() - 3);
  const std::string error = CommErrorOf(
      [&] { DecodeMessage<WorkerReport>(payload, 6, Tag::kWorkerReport); });
  EXPECT_NE(error.find("worker_report message (tag 2) from rank 6"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("the " + std::to_string(payload.size()) +
                       "-byte payload does not deserialise"),
            std::string::npos)
      << error;
}

TEST(DecodeMessage, NamesAGarbledClusterSetup) {
  // A camera that its constructor rejects, of width 0: the width follows
  // the version, the scope and the camera model.
  const ClusterSetup setup = test_support::SampleClusterSetup(4, 6);
  std::string payload = Serialize(setup);
  const size_t width_offset = sizeof(setup.version) +
                              Serialize(setup.problem.scope).size() +
                              sizeof(CameraModel);
  payload.replace(width_offset, sizeof(int), sizeof(int), '\0');
  const std::string error = CommErrorOf(
      [&] { DecodeMessage<ClusterSetup>(payload, 2, Tag::kClusterSetup); });
  EXPECT_NE(error.find("cluster_setup message (tag 3) from rank 2: the " +
                       std::to_string(payload.size()) +
                       "-byte payload does not deserialise"),
            std::string::npos)
      << error;
}

TEST(DecodeMessage, RejectsALengthBeyondThePayloadBeforeAllocating) {
  // An image file whose byte count claims a terabyte: the decoder fails on
  // the length instead of allocating it.
  ImageFile file;
  file.bytes = "png";
  std::string payload = Serialize(file);
  const size_t length_offset =
      sizeof(file.version) + sizeof(file.cluster) + sizeof(file.frame);
  const uint64_t claimed = uint64_t{1} << 40;
  payload.replace(length_offset, sizeof(claimed),
                  reinterpret_cast<const char*>(&claimed), sizeof(claimed));
  const std::string error = CommErrorOf(
      [&] { DecodeMessage<ImageFile>(payload, 3, Tag::kImageFile); });
  EXPECT_NE(error.find("image_file message (tag 7) from rank 3"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("a length of 1099511627776 with 3 bytes left"),
            std::string::npos)
      << error;
}

TEST(DecodeMessage, RejectsABoolThatIsNeitherZeroNorOne) {
  // The scope's first frame_is_shared flag, after the version, the cluster
  // and the frames, set to 63.
  const ClusterSetup setup = test_support::SampleClusterSetup(4, 6);
  std::string payload = Serialize(setup);
  const size_t flag_offset = sizeof(setup.version) + sizeof(int32_t) +
                             Serialize(setup.problem.scope.frames).size() +
                             sizeof(uint64_t);
  payload[flag_offset] = 63;
  const std::string error = CommErrorOf(
      [&] { DecodeMessage<ClusterSetup>(payload, 2, Tag::kClusterSetup); });
  EXPECT_NE(
      error.find("a bool of value 63 at offset " + std::to_string(flag_offset)),
      std::string::npos)
      << error;
}

TEST(DecodeMessage, NamesAPayloadTooShortForAVersion) {
  const std::string error = CommErrorOf(
      [] { DecodeMessage<ControlMessage>("ab", 2, Tag::kControl); });
  EXPECT_NE(error.find("control message (tag 1) from rank 2: the 2-byte "
                       "payload is too short for a protocol version"),
            std::string::npos)
      << error;
}

TEST(DecodeMessage, NamesBytesLeftOverAfterTheMessage) {
  const std::string control = Serialize(ControlMessage{});
  const std::string payload = control + "trailing bytes";
  const std::string error = CommErrorOf(
      [&] { DecodeMessage<ControlMessage>(payload, 1, Tag::kControl); });
  EXPECT_NE(error.find("control message (tag 1) from rank 1: the message "
                       "ends after " +
                       std::to_string(control.size()) + " of the payload's " +
                       std::to_string(payload.size()) + " bytes"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace dpba::proto
