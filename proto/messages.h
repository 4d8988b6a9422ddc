// Messages between the master (rank 0) and the workers, as
// cereal-serialisable structs (docs/design.md "Messages"). Every message
// carries the protocol version and serialises it first; a receiver rejects
// any other version.
//
// The distributed solver's messages, per outer iteration of Algorithm 1:
// ClusterSetup once per cluster before the first iteration, then an
// IterationCommand to each worker and an IterationReply back, and at the end
// FinalPoints. "Local order" is the order of a cluster's scope (ClusterScope,
// decomposition.h); "consensus frames" are its frames with
// frame_is_shared, those with a penalty.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <cereal/types/string.hpp>
#include <cereal/types/vector.hpp>

#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/photometric/photometric_problem.h"
#include "proto/serialize.h"

namespace dpba::proto {

constexpr uint32_t kProtocolVersion = 15;

// MPI tags, one per message type.
enum class Tag : int {
  kControl = 1,
  kWorkerReport = 2,
  kClusterSetup = 3,
  kIterationCommand = 4,
  kIterationReply = 5,
  kFinalPoints = 6,
  kImageFile = 7,
  kClusterState = 8,
  kObservationChunk = 9,
};
// "control", "worker_report", "cluster_setup", ...; "unknown" for a value
// without a name.
std::string ToString(Tag tag);

// What the master tells a worker to do next.
enum class Command : uint8_t {
  kFinish = 0,  // report and exit normally
  kAbort = 1,   // the run failed on the master; exit without output
  // Apply `log_level`, acknowledge with a WorkerReport (its error says why
  // the worker cannot serve the run), then wait for the next command.
  kConfigure = 2,
  // Receive `num_clusters` ClusterSetup messages (and with `restore` one
  // ClusterStates), then serve IterationCommands until kFinish or kAbort;
  // then wait for the next command.
  kSolve = 3,
};

struct ControlMessage {
  uint32_t version = kProtocolVersion;
  Command command = Command::kFinish;
  std::string reason;        // for kAbort: the master's error message
  std::string log_level;     // for kConfigure: the run's logging.level
  int32_t num_clusters = 0;  // for kSolve: the clusters dealt to this worker
  // For kSolve: the clusters' local states follow their setups, from a
  // checkpoint (docs/design.md "Checkpoints").
  bool restore = false;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, command, reason, log_level, num_clusters, restore);
  }
};

// A worker's account of itself, sent in reply to kFinish, or instead of it
// when the worker failed (`error` non-empty).
struct WorkerReport {
  uint32_t version = kProtocolVersion;
  int32_t rank = 0;
  std::string hostname;
  int64_t peak_rss_bytes = 0;
  int64_t bytes_sent = 0;
  int64_t bytes_received = 0;
  // dpba, summed over its outer iterations: CPU and wall time in the local
  // updates, and wall time waiting for the master's next command.
  double local_update_cpu_seconds = 0.0;
  double local_update_wall_seconds = 0.0;
  double wait_seconds = 0.0;
  int64_t num_observations = 0;  // residuals of the clusters it held
  std::string error;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, rank, hostname, peak_rss_bytes, bytes_sent, bytes_received,
       local_update_cpu_seconds, local_update_wall_seconds, wait_seconds,
       num_observations, error);
  }
};

// The options of a worker's local update, LM on eq. (9) (docs/design.md
// "Distributed formulation", local update): the structs themselves, which
// cross the wire through their one declaration (serialize.h).
struct LocalSolveSettings {
  LocalUpdateOptions local;        // dpba.local
  PhotometricOptions photometric;  // photometric
  // Image pyramid levels the worker builds (pba.pyramid.levels), >= 1.
  int32_t pyramid_levels = 1;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(local, photometric, pyramid_levels);
  }
};

// Master -> worker, once per cluster the worker holds: the cluster problem
// without its observations, which follow it as ObservationChunk messages,
// then the images its residuals read as ImageFile messages.
struct ClusterSetup {
  uint32_t version = kProtocolVersion;
  // Scope C^l and local data (MakeClusterProblem) with the host pixels but
  // no host patches (the worker makes them from the images), and nothing
  // per observation: problem.data.observations and the scope's
  // observations and weights are empty; the chunks bring them.
  ClusterProblem problem;
  int64_t num_observations = 0;  // |scope.observations|, in the chunks
  // Per local frame, when scope.frame_needs_image (empty otherwise): the
  // name of the frame's image in the map, for error messages.
  std::vector<std::string> image_names;
  LocalSolveSettings settings;

  int cluster() const { return problem.scope.cluster; }  // l

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, problem, num_observations, image_names, settings);
  }
};

// Master -> worker, after each ClusterSetup: its observations in local
// order with the scope's entries for them, at most kObservationsPerChunk a
// message, so that the master never holds a cluster's per-observation
// lists with their encoding (docs/design.md "Master memory"); as many as
// the setup's num_observations.
constexpr int64_t kObservationsPerChunk = int64_t{1} << 18;
struct ObservationChunk {
  uint32_t version = kProtocolVersion;
  int32_t cluster = 0;  // l
  int64_t first = 0;    // local index of observations[0]
  // Local observations [first, first + n) (ClusterObservations).
  std::vector<PhotometricObservation> observations;
  // The scope's observations and weights [first, first + n): whole-problem
  // index and 1/n_iqj of each.
  std::vector<int64_t> indices;
  std::vector<double> weights;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, cluster, first, observations, indices, weights);
  }
};

// Master -> worker, after each ClusterSetup's observations: one per local
// frame with scope.frame_needs_image, in local order, so that the master
// holds one image file at a time.
struct ImageFile {
  uint32_t version = kProtocolVersion;
  int32_t cluster = 0;  // l
  int64_t frame = 0;    // the frame's position in the cluster's scope
  std::string bytes;    // the file as read from disk, still encoded

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, cluster, frame, bytes);
  }
};

// What an IterationCommand tells a worker to do.
enum class IterationAction : uint8_t {
  // Per cluster: apply the gauge (eq. 11-12), set the penalties' targets
  // and weights, run the local update, then send an IterationReply.
  kIterate = 0,
  // Per cluster: evaluate the global cost at the globals and the gauge,
  // apply the gauge to the owned points, then send FinalPoints.
  kFinish = 1,
  // The run failed on the master: stop without a reply.
  kAbort = 2,
  // Send every cluster's local state (ClusterStates) for a checkpoint.
  kCheckpoint = 3,
};

// One cluster's part of an IterationCommand.
struct ClusterCommand {
  int32_t cluster = 0;  // l
  // Θ_i of the consensus frames of C^l in local order, at which the global
  // cost is evaluated.
  std::vector<FrameParameters> globals;
  // The penalties' targets Θ_i − u_i^l with multipliers
  // (ShiftedTarget, consensus.h), one per entry of `globals`; empty: the
  // globals themselves.
  std::vector<FrameParameters> targets;
  Gauge gauge;         // ξ^l, applied to the local variables first
  PenaltyWeights rho;  // ρ of every penalty (eq. 8)

  template <class Archive>
  void serialize(Archive& ar) {
    ar(cluster, globals, targets, gauge, rho);
  }
};

// Master -> worker, every outer iteration.
struct IterationCommand {
  uint32_t version = kProtocolVersion;
  IterationAction action = IterationAction::kIterate;
  std::string reason;  // for kAbort: the master's error message
  // For kIterate and kFinish: the pyramid level (0: full resolution, <
  // pyramid_levels) of this command's global costs and local updates; a
  // worker moves its clusters there first. Levels only go finer during a
  // solve (docs/design.md "Coarse to fine").
  int32_t level = 0;
  // For kIterate and kFinish: every cluster the worker holds.
  std::vector<ClusterCommand> clusters;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, action, reason, level, clusters);
  }
};

// One cluster's part of an IterationReply: its state after the local
// update, its costs and how the update went.
struct ClusterReply {
  int32_t cluster = 0;  // l
  // θ_i^l of the consensus frames of C^l, in local order.
  std::vector<FrameParameters> consensus_frames;
  // The frames of F^l, single-copy ones included, in local order: their
  // global indices and θ_i^l.
  std::vector<int64_t> partition_frames;
  std::vector<FrameParameters> partition_frame_values;
  double local_cost = 0.0;  // Σ w F at the new state: eq. (7) without P
  // The cluster's share of the global cost, eq. (1) over the residuals
  // hosted in F^l (docs/design.md "Distributed formulation", costs).
  double global_cost_share = 0.0;
  // The local update's LM (PhotometricSolveSummary).
  int32_t num_iterations = 0;
  int32_t num_successful_iterations = 0;
  double min_successful_lambda = 0.0;  // 0: no successful step
  double cpu_seconds = 0.0;            // in the local update
  double wall_seconds = 0.0;
  // Of wall_seconds: Ceres' preprocessing of the problem (once per Solve).
  double preprocessor_seconds = 0.0;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(cluster, consensus_frames, partition_frames, partition_frame_values,
       local_cost, global_cost_share, num_iterations, num_successful_iterations,
       min_successful_lambda, cpu_seconds, wall_seconds, preprocessor_seconds);
  }
};

// Worker -> master, in reply to IterationAction::kIterate.
struct IterationReply {
  uint32_t version = kProtocolVersion;
  std::vector<ClusterReply> clusters;  // every cluster the worker holds
  int64_t peak_rss_bytes = 0;          // the worker's, so far
  // Non-empty: the worker failed (on one cluster or on all of them), and
  // `clusters` is empty.
  std::string error;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, clusters, peak_rss_bytes, error);
  }
};

// The points one cluster owns (their host is in F^l).
struct ClusterPoints {
  int32_t cluster = 0;           // l
  std::vector<int64_t> points;   // global point indices, ascending
  std::vector<double> inv_dist;  // d_q^l, per entry of `points`
  // Grey level at each point's host pixel, per entry of `points` (the
  // master has no images; points.ply is coloured with it).
  std::vector<float> host_intensity;
  // The frames of F^l (global indices, ascending) and their final values in
  // the globals' gauge; the master keeps those of the single-copy frames.
  std::vector<int64_t> partition_frames;
  std::vector<FrameParameters> partition_frame_values;
  // The cluster's share of the global cost at the final globals (as in
  // ClusterReply), after the refit.
  double global_cost_share = 0.0;

  template <class Archive>
  void serialize(Archive& ar) {
    ar(cluster, points, inv_dist, host_intensity, partition_frames,
       partition_frame_values, global_cost_share);
  }
};

// Worker -> master, in reply to IterationAction::kFinish: the inverse
// distances of the refined map and the final global cost.
struct FinalPoints {
  uint32_t version = kProtocolVersion;
  std::vector<ClusterPoints> clusters;  // every cluster the worker holds
  std::string error;  // non-empty: the worker failed, `clusters` is empty

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, clusters, error);
  }
};

// One cluster's local state, all that a bit-identical continuation of its
// local updates needs (docs/design.md "Checkpoints").
struct ClusterState {
  int32_t cluster = 0;                  // l
  int32_t level = 0;                    // its pyramid level
  std::vector<FrameParameters> frames;  // θ_i^l, in scope order
  std::vector<double> inv_dist;         // d_q^l, in scope order
  double initial_lambda = 0.0;          // the next local update's first λ

  template <class Archive>
  void serialize(Archive& ar) {
    ar(cluster, level, frames, inv_dist, initial_lambda);
  }
};

// Worker -> master in reply to IterationAction::kCheckpoint, every cluster
// the worker holds; master -> worker after the setups of a restored run, the
// clusters dealt to it.
struct ClusterStates {
  uint32_t version = kProtocolVersion;
  std::vector<ClusterState> clusters;
  std::string error;  // non-empty: the worker failed, `clusters` is empty

  template <class Archive>
  void serialize(Archive& ar) {
    ar(version, clusters, error);
  }
};

}  // namespace dpba::proto
