// Sample values of the structs the messages carry, every field set to
// something other than its default (and the same on every call, on every
// rank), and gtest expectations that two of them agree field by field: what
// the round-trip and transfer tests of proto/ compare.
#pragma once

#include "common/geometry/camera.h"
#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "proto/messages.h"

namespace dpba {
namespace test_support {

Camera SampleCamera();  // radtan, with distortion
FrameParameters SampleFrame(int k);
HostPatch SampleHostPatch(int k);
PhotometricObservation SampleObservation(int k);
PenaltyWeights SamplePenaltyWeights();
FramePenalty SampleFramePenalty(int k);
// num_frames >= 2 frames, num_points points with two observations each, a
// penalty on every other frame and a constant frame.
PhotometricProblemData SampleProblemData(int num_frames, int num_points);
// The scope of SampleProblemData(num_frames, num_points) in a map three
// times its size.
ClusterScope SampleScope(int num_frames, int num_points);
ClusterProblem SampleClusterProblem(int num_frames, int num_points);
Gauge SampleGauge();

proto::LocalSolveSettings SampleLocalSolveSettings();
// SampleClusterProblem(num_frames, num_points) with image names for the
// frames that need one.
proto::ClusterSetup SampleClusterSetup(int num_frames, int num_points);
// An image file of `bytes` bytes (every byte value, NUL included).
proto::ImageFile SampleImageFile(int bytes);
proto::ObservationChunk SampleObservationChunk(int num_observations);
// Two clusters each.
proto::IterationCommand SampleIterationCommand();
proto::IterationReply SampleIterationReply();
proto::FinalPoints SampleFinalPoints();
// SampleFinalPoints fitted to a worker that holds the two clusters
// `held_clusters`, cluster l owning owned_points[l] points (numbered from 0
// on, in the order held), with partition frames below num_frames: what
// FinalPointsMismatch accepts for that worker.
proto::FinalPoints SampleFittingFinalPoints(
    const std::vector<int>& held_clusters,
    const std::vector<size_t>& owned_points, int64_t num_frames);

void ExpectSame(const Camera& expected, const Camera& actual);
void ExpectSame(const HostPatch& expected, const HostPatch& actual);
void ExpectSame(const PhotometricObservation& expected,
                const PhotometricObservation& actual);
void ExpectSame(const PenaltyWeights& expected, const PenaltyWeights& actual);
void ExpectSame(const FramePenalty& expected, const FramePenalty& actual);
void ExpectSame(const PhotometricProblemData& expected,
                const PhotometricProblemData& actual);
void ExpectSame(const ClusterScope& expected, const ClusterScope& actual);
void ExpectSame(const ClusterProblem& expected, const ClusterProblem& actual);
void ExpectSame(const Gauge& expected, const Gauge& actual);
void ExpectSame(const proto::LocalSolveSettings& expected,
                const proto::LocalSolveSettings& actual);
void ExpectSame(const proto::ClusterSetup& expected,
                const proto::ClusterSetup& actual);
void ExpectSame(const proto::ImageFile& expected,
                const proto::ImageFile& actual);
void ExpectSame(const proto::ObservationChunk& expected,
                const proto::ObservationChunk& actual);
void ExpectSame(const proto::ClusterCommand& expected,
                const proto::ClusterCommand& actual);
void ExpectSame(const proto::IterationCommand& expected,
                const proto::IterationCommand& actual);
void ExpectSame(const proto::ClusterReply& expected,
                const proto::ClusterReply& actual);
void ExpectSame(const proto::IterationReply& expected,
                const proto::IterationReply& actual);
void ExpectSame(const proto::ClusterPoints& expected,
                const proto::ClusterPoints& actual);
void ExpectSame(const proto::FinalPoints& expected,
                const proto::FinalPoints& actual);

}  // namespace test_support
}  // namespace dpba
