#include "proto/serialize.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "proto/communicator.h"
#include "tests/proto/samples.h"

namespace dpba {
namespace {

using proto::Deserialize;
using proto::Serialize;
using namespace test_support;

template <class T>
T RoundTrip(const T& value) {
  return Deserialize<T>(Serialize(value));
}

TEST(SerializeCamera, RoundTripOfEveryModel) {
  const Camera radtan = SampleCamera();
  ExpectSame(radtan, RoundTrip(radtan));
  const Camera fisheye(CameraModel::kKannalaBrandt, 640, 512,
                       {190.97, 190.97, 254.93, 256.89},
                       {0.0034, 0.0008, -0.0005, 0.0001});
  ExpectSame(fisheye, RoundTrip(fisheye));
  const Camera pinhole(CameraModel::kPinhole, 160, 120, {150, 151, 79.5, 59.5},
                       {});
  ExpectSame(pinhole, RoundTrip(pinhole));
}

TEST(SerializeCamera, DefaultCameraStaysDefault) {
  ExpectSame(Camera(), RoundTrip(Camera()));
}

TEST(SerializeCamera, LoadingRejectsWhatTheConstructorRejects) {
  std::string bytes = Serialize(SampleCamera());
  // The width follows the model (an int): a negative width.
  const int negative_width = -752;
  bytes.replace(sizeof(int), sizeof(int),
                reinterpret_cast<const char*>(&negative_width), sizeof(int));
  EXPECT_THROW(Deserialize<Camera>(bytes), std::invalid_argument);
}

TEST(SerializeFrameParameters, RoundTrip) {
  const FrameParameters frame = SampleFrame(3);
  EXPECT_EQ(RoundTrip(frame), frame);
}

TEST(SerializeHostPatch, RoundTrip) {
  const HostPatch patch = SampleHostPatch(5);
  ExpectSame(patch, RoundTrip(patch));
}

TEST(SerializePhotometricObservation, RoundTrip) {
  const PhotometricObservation observation = SampleObservation(2);
  ExpectSame(observation, RoundTrip(observation));
}

TEST(SerializePenaltyWeights, RoundTrip) {
  ExpectSame(SamplePenaltyWeights(), RoundTrip(SamplePenaltyWeights()));
}

TEST(SerializeFramePenalty, RoundTrip) {
  const FramePenalty penalty = SampleFramePenalty(4);
  ExpectSame(penalty, RoundTrip(penalty));
}

TEST(SerializePhotometricProblemData, RoundTrip) {
  const PhotometricProblemData data = SampleProblemData(6, 9);
  ExpectSame(data, RoundTrip(data));
}

TEST(SerializePhotometricProblemData, EmptyRoundTrip) {
  ExpectSame(PhotometricProblemData{}, RoundTrip(PhotometricProblemData{}));
}

TEST(SerializeClusterScope, RoundTrip) {
  const ClusterScope scope = SampleScope(7, 10);
  ExpectSame(scope, RoundTrip(scope));
}

TEST(SerializeClusterProblem, RoundTrip) {
  const ClusterProblem problem = SampleClusterProblem(5, 8);
  ExpectSame(problem, RoundTrip(problem));
}

TEST(SerializeGauge, RoundTrip) {
  ExpectSame(SampleGauge(), RoundTrip(SampleGauge()));
  ExpectSame(Gauge::Identity(), RoundTrip(Gauge::Identity()));
}

}  // namespace
}  // namespace dpba
