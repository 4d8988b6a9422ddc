#include "tests/proto/samples.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/util/options.h"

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
    data.host_pixels.emplace_back(3.25 + q, 7.5 + 0.5 * q);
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

proto::LocalSolveSettings SampleLocalSolveSettings() {
  proto::LocalSolveSettings settings;
  // Every field off its default, so that a field the wire drops shows.
  settings.local.max_iterations = 7;
  settings.local.max_successful_iterations = 3;
  settings.local.max_initial_lambda = 3e-5;
  settings.local.lm.linear_system.num_threads = 4;
  settings.local.lm.solver = PhotometricSolver::kCeres;
  settings.local.lm.linear_system.linear_solver = LinearSolver::kIterativeSchur;
  settings.local.lm.linear_system.sparse_library = SparseLibrary::kSuiteSparse;
  settings.local.lm.min_inv_dist = 2.5e-5;
  settings.local.refit_iterations = 6;
  settings.photometric.huber_gamma = 9.0;
  settings.photometric.target_margin_px = 3.5;
  settings.photometric.outlier_threshold = 14.0;
  settings.photometric.jacobians = PhotometricJacobians::kAutodiff;
  settings.photometric.interpolation = ImageInterpolation::kBicubic;
  settings.pyramid_levels = 3;
  return settings;
}

proto::ClusterSetup SampleClusterSetup(int num_frames, int num_points) {
  proto::ClusterSetup setup;
  setup.problem = SampleClusterProblem(num_frames, num_points);
  const ClusterScope& scope = setup.problem.scope;
  for (size_t i = 0; i < scope.frames.size(); ++i) {
    setup.image_names.push_back(scope.frame_needs_image[i]
                                    ? "images/" + std::to_string(i) + ".png"
                                    : std::string());
  }
  setup.num_observations = int64_t{3} << 33;
  setup.settings = SampleLocalSolveSettings();
  return setup;
}

proto::ImageFile SampleImageFile(int bytes) {
  proto::ImageFile image;
  image.cluster = 3;
  image.frame = 5;
  for (int k = 0; k < bytes; ++k) {
    image.bytes.push_back(static_cast<char>((31 * k + 7) % 256));
  }
  return image;
}

proto::ObservationChunk SampleObservationChunk(int num_observations) {
  proto::ObservationChunk chunk;
  chunk.cluster = 2;
  chunk.first = 262144;
  for (int k = 0; k < num_observations; ++k) {
    chunk.observations.push_back(SampleObservation(k));
    chunk.indices.push_back(int64_t{5} << 32 | (3 * k + 1));
    chunk.weights.push_back(1.0 / (k % 3 + 1));
  }
  return chunk;
}

proto::IterationCommand SampleIterationCommand() {
  proto::IterationCommand command;
  command.action = proto::IterationAction::kAbort;
  command.reason = "worker 2 failed: cluster 4: out of memory";
  command.level = 2;
  for (int l : {1, 4}) {
    proto::ClusterCommand cluster;
    cluster.cluster = l;
    for (int k = 0; k < 2 + l; ++k) {
      cluster.globals.push_back(SampleFrame(l + k));
      cluster.targets.push_back(SampleFrame(2 * l + k));
    }
    cluster.gauge = SampleGauge();
    cluster.gauge.s_tilde += l;
    cluster.rho = SamplePenaltyWeights();
    cluster.rho.b += l;
    command.clusters.push_back(cluster);
  }
  return command;
}

proto::IterationReply SampleIterationReply() {
  proto::IterationReply reply;
  for (int l : {0, 3}) {
    proto::ClusterReply cluster;
    cluster.cluster = l;
    for (int k = 0; k < 3; ++k) {
      cluster.consensus_frames.push_back(SampleFrame(10 * l + k));
    }
    for (int k = 0; k < 4; ++k) {
      cluster.partition_frames.push_back(5 * l + 2 * k);
      cluster.partition_frame_values.push_back(SampleFrame(20 * l + k));
    }
    cluster.local_cost = 1234.5 + l;
    cluster.global_cost_share = 987.25 + l;
    cluster.num_iterations = 9;
    cluster.num_successful_iterations = 2;
    cluster.min_successful_lambda = 1.5e-5;
    cluster.cpu_seconds = 3.75;
    cluster.wall_seconds = 1.125;
    cluster.preprocessor_seconds = 0.375;
    reply.clusters.push_back(cluster);
  }
  reply.peak_rss_bytes = int64_t{3} << 32;
  reply.error = "cluster 3: Ceres failed";
  return reply;
}

proto::FinalPoints SampleFinalPoints() {
  proto::FinalPoints final_points;
  for (int l : {2, 5}) {
    proto::ClusterPoints cluster;
    cluster.cluster = l;
    for (int k = 0; k < 5; ++k) {
      cluster.points.push_back(100 * l + 3 * k);
      cluster.inv_dist.push_back(0.125 * (k + 1) + l);
      cluster.host_intensity.push_back(17.5f * k + l);
    }
    for (int k = 0; k < 3; ++k) {
      cluster.partition_frames.push_back(10 * l + k);
      cluster.partition_frame_values.push_back(SampleFrame(l + 2 * k));
    }
    cluster.global_cost_share = 1234.5 * l;
    final_points.clusters.push_back(cluster);
  }
  return final_points;
}

proto::FinalPoints SampleFittingFinalPoints(
    const std::vector<int>& held_clusters,
    const std::vector<size_t>& owned_points, int64_t num_frames) {
  proto::FinalPoints points = SampleFinalPoints();
  EXPECT_EQ(held_clusters.size(), points.clusters.size());
  int64_t next_point = 0;
  for (size_t n = 0; n < points.clusters.size(); ++n) {
    proto::ClusterPoints& cluster = points.clusters[n];
    cluster.cluster = held_clusters.at(n);
    const size_t owned = owned_points.at(cluster.cluster);
    cluster.points.resize(owned);
    for (int64_t& q : cluster.points) q = next_point++;
    cluster.inv_dist.resize(owned);
    cluster.host_intensity.resize(owned);
    for (int64_t& i : cluster.partition_frames) i %= num_frames;
  }
  return points;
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
  EXPECT_EQ(actual.host_pixels, expected.host_pixels);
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

void ExpectSame(const proto::LocalSolveSettings& expected,
                const proto::LocalSolveSettings& actual) {
  // Every field, as the config would write it.
  proto::LocalSolveSettings e = expected, a = actual;
  EXPECT_EQ(OptionsToYaml(a.local), OptionsToYaml(e.local));
  EXPECT_EQ(OptionsToYaml(a.photometric), OptionsToYaml(e.photometric));
  EXPECT_EQ(actual.pyramid_levels, expected.pyramid_levels);
}

void ExpectSame(const proto::ClusterSetup& expected,
                const proto::ClusterSetup& actual) {
  EXPECT_EQ(actual.version, expected.version);
  ExpectSame(expected.problem, actual.problem);
  EXPECT_EQ(actual.num_observations, expected.num_observations);
  EXPECT_EQ(actual.image_names, expected.image_names);
  ExpectSame(expected.settings, actual.settings);
}

void ExpectSame(const proto::ImageFile& expected,
                const proto::ImageFile& actual) {
  EXPECT_EQ(actual.version, expected.version);
  EXPECT_EQ(actual.cluster, expected.cluster);
  EXPECT_EQ(actual.frame, expected.frame);
  EXPECT_EQ(actual.bytes, expected.bytes);
}

void ExpectSame(const proto::ObservationChunk& expected,
                const proto::ObservationChunk& actual) {
  EXPECT_EQ(actual.version, expected.version);
  EXPECT_EQ(actual.cluster, expected.cluster);
  EXPECT_EQ(actual.first, expected.first);
  ExpectSameElements(expected.observations, actual.observations);
  EXPECT_EQ(actual.indices, expected.indices);
  EXPECT_EQ(actual.weights, expected.weights);
}

void ExpectSame(const proto::ClusterCommand& expected,
                const proto::ClusterCommand& actual) {
  EXPECT_EQ(actual.cluster, expected.cluster);
  EXPECT_EQ(actual.globals, expected.globals);
  EXPECT_EQ(actual.targets, expected.targets);
  ExpectSame(expected.gauge, actual.gauge);
  ExpectSame(expected.rho, actual.rho);
}

void ExpectSame(const proto::IterationCommand& expected,
                const proto::IterationCommand& actual) {
  EXPECT_EQ(actual.version, expected.version);
  EXPECT_EQ(actual.action, expected.action);
  EXPECT_EQ(actual.reason, expected.reason);
  EXPECT_EQ(actual.level, expected.level);
  ExpectSameElements(expected.clusters, actual.clusters);
}

void ExpectSame(const proto::ClusterReply& expected,
                const proto::ClusterReply& actual) {
  EXPECT_EQ(actual.cluster, expected.cluster);
  EXPECT_EQ(actual.consensus_frames, expected.consensus_frames);
  EXPECT_EQ(actual.partition_frames, expected.partition_frames);
  EXPECT_EQ(actual.partition_frame_values, expected.partition_frame_values);
  EXPECT_EQ(actual.local_cost, expected.local_cost);
  EXPECT_EQ(actual.global_cost_share, expected.global_cost_share);
  EXPECT_EQ(actual.num_iterations, expected.num_iterations);
  EXPECT_EQ(actual.num_successful_iterations,
            expected.num_successful_iterations);
  EXPECT_EQ(actual.min_successful_lambda, expected.min_successful_lambda);
  EXPECT_EQ(actual.cpu_seconds, expected.cpu_seconds);
  EXPECT_EQ(actual.wall_seconds, expected.wall_seconds);
  EXPECT_EQ(actual.preprocessor_seconds, expected.preprocessor_seconds);
}

void ExpectSame(const proto::IterationReply& expected,
                const proto::IterationReply& actual) {
  EXPECT_EQ(actual.version, expected.version);
  ExpectSameElements(expected.clusters, actual.clusters);
  EXPECT_EQ(actual.peak_rss_bytes, expected.peak_rss_bytes);
  EXPECT_EQ(actual.error, expected.error);
}

void ExpectSame(const proto::ClusterPoints& expected,
                const proto::ClusterPoints& actual) {
  EXPECT_EQ(actual.cluster, expected.cluster);
  EXPECT_EQ(actual.points, expected.points);
  EXPECT_EQ(actual.inv_dist, expected.inv_dist);
  EXPECT_EQ(actual.host_intensity, expected.host_intensity);
  EXPECT_EQ(actual.partition_frames, expected.partition_frames);
  EXPECT_EQ(actual.partition_frame_values, expected.partition_frame_values);
  EXPECT_EQ(actual.global_cost_share, expected.global_cost_share);
}

void ExpectSame(const proto::FinalPoints& expected,
                const proto::FinalPoints& actual) {
  EXPECT_EQ(actual.version, expected.version);
  ExpectSameElements(expected.clusters, actual.clusters);
}

}  // namespace test_support
}  // namespace dpba
