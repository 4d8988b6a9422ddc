#include "tests/proto/samples.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace dpba {
namespace test_support {
namespace {

// Element by element, each under its index.
template <class T>
void ExpectSameElements(const std::vector<T>& expected,
                        const std::vector<T>& actual) {
  ASSERT_EQ(actual.size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) {
    SCOPED_TRACE("element " + std::to_string(k));
    ExpectSame(expected[k], actual[k]);
  }
}

}  // namespace

Camera SampleCamera() {
  return Camera(CameraModel::kRadTan, 752, 480,
                {458.654, 457.296, 367.215, 248.375},
                {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}

FrameParameters SampleFrame(int k) {
  return {0.1 * k,   -0.2,  0.3,      0.927 + k, 1.5 * k,
          -2.25 - k, 3.125, 0.01 * k, -4.5 + k};
}

HostPatch SampleHostPatch(int k) {
  HostPatch patch;
  for (int p = 0; p < kPatternSize; ++p) {
    for (int c = 0; c < 3; ++c) {
      patch.bearing_host[p][c] = 0.01f * static_cast<float>(k + 3 * p + c);
    }
    patch.intensity_host[p] = 12.5f * static_cast<float>(p + 1) + k;
  }
  patch.valid_mask = static_cast<uint8_t>(0xb7 ^ k);
  return patch;
}

PhotometricObservation SampleObservation(int k) {
  return {3 + k, 7 + 2 * k, 11 + k, 0.5 / (k + 1)};
}

PenaltyWeights SamplePenaltyWeights() { return {125.5, 250.25, 3.5, 0.0625}; }

FramePenalty SampleFramePenalty(int k) {
  return {2 * k + 1, SampleFrame(100 + k), SamplePenaltyWeights()};
}

PhotometricProblemData SampleProblemData(int num_frames, int num_points) {
  PhotometricProblemData data;
  data.camera = SampleCamera();
  for (int i = 0; i < num_frames; ++i) data.frames.push_back(SampleFrame(i));
  for (int q = 0; q < num_points; ++q) {
    const int host = q % num_frames;
    data.point_hosts.push_back(host);
    data.patches.push_back(SampleHostPatch(q));
    data.inv_dist.push_back(0.25 + 0.001 * q);
    for (int j : {(host + 1) % num_frames, (host + 2) % num_frames}) {
      data.observations.push_back({host, q, j, 1.0 / (1 + j % 3)});
    }
  }
  for (int i = 0; i < num_frames; i += 2) {
    data.penalties.push_back({i, SampleFrame(50 + i), SamplePenaltyWeights()});
  }
  data.constant_frames = {num_frames - 1};
  return data;
}

ClusterScope SampleScope(int num_frames, int num_points) {
  ClusterScope scope;
  scope.cluster = 3;
  for (int i = 0; i < num_frames; ++i) {
    scope.frames.push_back(3 * i + 1);
    scope.frame_is_shared.push_back(i % 2 == 0);
    scope.frame_in_partition.push_back(i % 3 != 2);
    scope.frame_needs_image.push_back(i != 0);
  }
  for (int q = 0; q < num_points; ++q) {
    scope.points.push_back(3 * q + 2);
    scope.point_is_owned.push_back(q % 4 != 1);
    for (int o = 0; o < 2; ++o) {
      scope.observations.push_back(6 * q + o);
      scope.weights.push_back(1.0 / (1 + (q + o) % 3));
    }
  }
  scope.kappa = 2.0 * scope.observations.size() / num_frames;
  return scope;
}

ClusterProblem SampleClusterProblem(int num_frames, int num_points) {
  return {SampleScope(num_frames, num_points),
          SampleProblemData(num_frames, num_points)};
}

Gauge SampleGauge() {
  Gauge gauge;
  gauge.R_tilde << 0.36, 0.48, -0.8, -0.8, 0.6, 0.0, 0.48, 0.64, 0.6;
  gauge.t_tilde << 0.5, -1.25, 2.0;
  gauge.s_tilde = 1.125;
  gauge.a_tilde = -0.375;
  return gauge;
}

void ExpectSame(const Camera& expected, const Camera& actual) {
  EXPECT_EQ(actual.model(), expected.model());
  EXPECT_EQ(actual.width(), expected.width());
  EXPECT_EQ(actual.height(), expected.height());
  EXPECT_EQ(actual.intrinsics(), expected.intrinsics());
  EXPECT_EQ(actual.distortion(), expected.distortion());
  // Derived by the constructor, not serialised.
  EXPECT_EQ(actual.max_theta(), expected.max_theta());
  EXPECT_EQ(actual.max_radius2(), expected.max_radius2());
}

void ExpectSame(const HostPatch& expected, const HostPatch& actual) {
  for (int p = 0; p < kPatternSize; ++p) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(actual.bearing_host[p][c], expected.bearing_host[p][c])
          << "pixel " << p << " coordinate " << c;
    }
    EXPECT_EQ(actual.intensity_host[p], expected.intensity_host[p])
        << "pixel " << p;
  }
  EXPECT_EQ(actual.valid_mask, expected.valid_mask);
}

void ExpectSame(const PhotometricObservation& expected,
                const PhotometricObservation& actual) {
  EXPECT_EQ(actual.host, expected.host);
  EXPECT_EQ(actual.point, expected.point);
  EXPECT_EQ(actual.target, expected.target);
  EXPECT_EQ(actual.weight, expected.weight);
}

void ExpectSame(const PenaltyWeights& expected, const PenaltyWeights& actual) {
  EXPECT_EQ(actual.rotation, expected.rotation);
  EXPECT_EQ(actual.translation, expected.translation);
  EXPECT_EQ(actual.a, expected.a);
  EXPECT_EQ(actual.b, expected.b);
}

void ExpectSame(const FramePenalty& expected, const FramePenalty& actual) {
  EXPECT_EQ(actual.frame, expected.frame);
  EXPECT_EQ(actual.global, expected.global);
  ExpectSame(expected.rho, actual.rho);
}

void ExpectSame(const PhotometricProblemData& expected,
                const PhotometricProblemData& actual) {
  ExpectSame(expected.camera, actual.camera);
  EXPECT_EQ(actual.frames, expected.frames);
  EXPECT_EQ(actual.point_hosts, expected.point_hosts);
  ExpectSameElements(expected.patches, actual.patches);
  EXPECT_EQ(actual.inv_dist, expected.inv_dist);
  ExpectSameElements(expected.observations, actual.observations);
  ExpectSameElements(expected.penalties, actual.penalties);
  EXPECT_EQ(actual.constant_frames, expected.constant_frames);
}

void ExpectSame(const ClusterScope& expected, const ClusterScope& actual) {
  EXPECT_EQ(actual.cluster, expected.cluster);
  EXPECT_EQ(actual.frames, expected.frames);
  EXPECT_EQ(actual.frame_is_shared, expected.frame_is_shared);
  EXPECT_EQ(actual.frame_in_partition, expected.frame_in_partition);
  EXPECT_EQ(actual.frame_needs_image, expected.frame_needs_image);
  EXPECT_EQ(actual.points, expected.points);
  EXPECT_EQ(actual.point_is_owned, expected.point_is_owned);
  EXPECT_EQ(actual.observations, expected.observations);
  EXPECT_EQ(actual.weights, expected.weights);
  EXPECT_EQ(actual.kappa, expected.kappa);
}

void ExpectSame(const ClusterProblem& expected, const ClusterProblem& actual) {
  ExpectSame(expected.scope, actual.scope);
  ExpectSame(expected.data, actual.data);
}

void ExpectSame(const Gauge& expected, const Gauge& actual) {
  EXPECT_EQ(actual.R_tilde, expected.R_tilde);
  EXPECT_EQ(actual.t_tilde, expected.t_tilde);
  EXPECT_EQ(actual.s_tilde, expected.s_tilde);
  EXPECT_EQ(actual.a_tilde, expected.a_tilde);
}

}  // namespace test_support
}  // namespace dpba
