#include "common/partition/consensus.h"

#include <cmath>
#include <stdexcept>

#include "common/util/options.h"

namespace dpba {
namespace {

// (R_i, t_i, a_i, b_i) of a frame block.
struct FrameState {
  Mat3 R;
  Vec3 t;
  double a;
  double b;
};

FrameState ToState(const FrameParameters& parameters) {
  const SE3 cam_from_world = CamFromWorld(parameters);
  return {cam_from_world.RotationMatrix(), cam_from_world.translation,
          parameters[7], parameters[8]};
}

FrameParameters ToParameters(const Mat3& R, const Vec3& t, double a, double b) {
  return ToFrameParameters(SE3(Quat(R), t), a, b);
}

void CheckSizes(const ClusterCopies& cluster, size_t num_globals,
                const char* caller) {
  const auto fail = [caller](const std::string& what) {
    throw std::invalid_argument(std::string(caller) + ": " + what);
  };
  if (cluster.frames.size() != cluster.local.size()) {
    fail("need one local copy per frame");
  }
  if (!cluster.duals.empty() && cluster.duals.size() != cluster.frames.size()) {
    fail("need one dual per frame or none");
  }
  for (int64_t i : cluster.frames) {
    if (i < 0 || static_cast<size_t>(i) >= num_globals) {
      fail("frame index " + std::to_string(i) + " out of range");
    }
  }
}

}  // namespace

bool ConsensusOptions::Check(std::string* why) const {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  return CheckField(positive(rho0), "rho0", "> 0 and finite", rho0, why) &&
         CheckField(positive(alpha_rotation), "alpha_rotation",
                    "> 0 and finite", alpha_rotation, why) &&
         CheckField(positive(alpha_translation), "alpha_translation",
                    "> 0 and finite", alpha_translation, why) &&
         CheckField(positive(alpha_a), "alpha_a", "> 0 and finite", alpha_a,
                    why) &&
         CheckField(positive(alpha_b), "alpha_b", "> 0 and finite", alpha_b,
                    why) &&
         CheckField(std::isfinite(beta) && beta >= 1.0, "beta",
                    ">= 1 and finite", beta, why) &&
         CheckField(max_inner_iterations >= 1, "max_inner_iterations", ">= 1",
                    max_inner_iterations, why) &&
         CheckField(scale_tolerance >= 0.0 && scale_tolerance < 1.0,
                    "scale_tolerance", "in [0, 1)", scale_tolerance, why);
}

double ConsensusKappa(const Decomposition& decomposition) {
  double num_residual_ends = 0.0;
  double num_local_frames = 0.0;
  for (const ClusterScope& scope : decomposition.clusters) {
    num_residual_ends += 2.0 * static_cast<double>(scope.observations.size());
    num_local_frames += static_cast<double>(scope.frames.size());
  }
  return num_local_frames == 0.0 ? 0.0 : num_residual_ends / num_local_frames;
}

PenaltyWeights ConsensusPenaltyWeights(const ConsensusOptions& options,
                                       double kappa, int outer_iteration) {
  const double base =
      kappa * options.rho0 * std::pow(options.beta, outer_iteration);
  PenaltyWeights rho;
  rho.rotation = base * options.alpha_rotation;
  rho.translation = base * options.alpha_translation;
  rho.a = base * options.alpha_a;
  rho.b = base * options.alpha_b;
  return rho;
}

ClusterCopies MakeClusterCopies(const ClusterScope& scope,
                                const std::vector<FrameParameters>& local) {
  if (local.size() != scope.frames.size() ||
      scope.frame_is_shared.size() != scope.frames.size()) {
    throw std::invalid_argument(
        "MakeClusterCopies: need one local frame per scope frame");
  }
  ClusterCopies copies;
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    if (!scope.frame_is_shared[k]) continue;
    copies.frames.push_back(scope.frames[k]);
    copies.local.push_back(local[k]);
  }
  return copies;
}

FrameParameters ApplyGauge(const Gauge& gauge, const FrameParameters& local) {
  const FrameState state = ToState(local);
  // Eq. (11)-(12).
  return ToParameters(state.R * gauge.R_tilde,
                      state.R * gauge.t_tilde + gauge.s_tilde * state.t,
                      state.a + gauge.a_tilde, state.b);
}

void ApplyGauge(const Gauge& gauge, std::vector<FrameParameters>* frames,
                std::vector<double>* inv_dist) {
  if (!(gauge.s_tilde > 0.0)) {
    throw std::invalid_argument("ApplyGauge: the scale must be positive, got " +
                                std::to_string(gauge.s_tilde));
  }
  for (FrameParameters& frame : *frames) frame = ApplyGauge(gauge, frame);
  for (double& d : *inv_dist) d /= gauge.s_tilde;
}

void UpdateGlobals(const std::vector<ClusterCopies>& clusters,
                   const std::vector<Gauge>& gauges,
                   std::vector<FrameParameters>* globals) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("UpdateGlobals: " + what);
  };
  if (gauges.size() != clusters.size()) fail("need one gauge per cluster");
  const size_t num_frames = globals->size();
  std::vector<int> copies(num_frames, 0);
  std::vector<int> last_cluster(num_frames, -1);
  for (size_t l = 0; l < clusters.size(); ++l) {
    CheckSizes(clusters[l], num_frames, "UpdateGlobals");
    for (int64_t i : clusters[l].frames) {
      if (last_cluster[i] == static_cast<int>(l)) {
        fail("frame " + std::to_string(i) + " listed twice in cluster " +
             std::to_string(l));
      }
      last_cluster[i] = static_cast<int>(l);
      ++copies[i];
    }
  }
  for (size_t i = 0; i < num_frames; ++i) {
    if (copies[i] == 1) {
      fail("frame " + std::to_string(i) +
           " has a single copy, it takes no part in the consensus");
    }
  }

  // Sums of the gauge-transformed copies; Proj_SO3 of the sum is that of
  // the mean.
  std::vector<FrameState> sums(num_frames,
                               {Mat3::Zero(), Vec3::Zero(), 0.0, 0.0});
  for (size_t l = 0; l < clusters.size(); ++l) {
    const ClusterCopies& cluster = clusters[l];
    for (size_t k = 0; k < cluster.frames.size(); ++k) {
      const FrameState copy = ToState(ApplyGauge(gauges[l], cluster.local[k]));
      FrameState& sum = sums[cluster.frames[k]];
      sum.R += copy.R;
      sum.t += copy.t;
      sum.a += copy.a;
      sum.b += copy.b;
      if (cluster.duals.empty()) continue;
      const CopyDual& dual = cluster.duals[k];
      sum.R += dual.R;
      sum.t += dual.t;
      sum.a += dual.a;
      sum.b += dual.b;
    }
  }
  for (size_t i = 0; i < num_frames; ++i) {
    if (copies[i] == 0) continue;
    const double m_i = copies[i];
    const FrameState& sum = sums[i];
    // Eq. (22)-(25).
    (*globals)[i] = ToParameters(ProjectToSO3(sum.R), sum.t / m_i, sum.a / m_i,
                                 sum.b / m_i);
  }
}

FrameParameters ShiftedTarget(const FrameParameters& global,
                              const CopyDual& dual) {
  const FrameState state = ToState(global);
  return ToParameters(ProjectToSO3(state.R - dual.R), state.t - dual.t,
                      state.a - dual.a, state.b - dual.b);
}

void UpdateDuals(const Gauge& gauge,
                 const std::vector<FrameParameters>& globals, double scale,
                 ClusterCopies* cluster) {
  CheckSizes(*cluster, globals.size(), "UpdateDuals");
  cluster->duals.resize(cluster->frames.size());
  for (size_t k = 0; k < cluster->frames.size(); ++k) {
    const FrameState copy = ToState(ApplyGauge(gauge, cluster->local[k]));
    const FrameState global = ToState(globals[cluster->frames[k]]);
    CopyDual& dual = cluster->duals[k];
    dual.R = scale * dual.R + (copy.R - global.R);
    dual.t = scale * dual.t + (copy.t - global.t);
    dual.a = scale * dual.a + (copy.a - global.a);
    dual.b = scale * dual.b + (copy.b - global.b);
  }
}

ConsensusResidual ComputeConsensusResidual(
    const std::vector<ClusterCopies>& clusters,
    const std::vector<Gauge>& gauges,
    const std::vector<FrameParameters>& globals) {
  if (gauges.size() != clusters.size()) {
    throw std::invalid_argument(
        "ComputeConsensusResidual: need one gauge per cluster");
  }
  double rotation = 0.0, translation = 0.0;
  size_t num_copies = 0;
  for (size_t l = 0; l < clusters.size(); ++l) {
    CheckSizes(clusters[l], globals.size(), "ComputeConsensusResidual");
    for (size_t k = 0; k < clusters[l].frames.size(); ++k) {
      const FrameState copy =
          ToState(ApplyGauge(gauges[l], clusters[l].local[k]));
      const FrameState global = ToState(globals[clusters[l].frames[k]]);
      rotation += (copy.R - global.R).squaredNorm();
      translation += (copy.t - global.t).squaredNorm();
      ++num_copies;
    }
  }
  if (num_copies == 0) return {};
  const double n = static_cast<double>(num_copies);
  return {std::sqrt(rotation / n), std::sqrt(translation / n)};
}

GaugeUpdate UpdateGauge(const ClusterCopies& cluster,
                        const std::vector<FrameParameters>& globals,
                        double scale_tolerance) {
  CheckSizes(cluster, globals.size(), "UpdateGauge");
  GaugeUpdate update;
  const size_t n = cluster.frames.size();
  if (n == 0) {
    update.degenerate = true;
    return update;
  }
  // With u_i = (R_i^l)ᵀ t_i^l and v_i = (R_i^l)ᵀ t_i, the translation term
  // of eq. (13) is Σ ‖v_i − t̃ − s̃ u_i‖²: A12 = n ū, b1 = n v̄,
  // A22 = Σ ‖u_i‖², b2 = Σ u_iᵀ v_i, and the Schur terms of eq. (34)-(35)
  // are A_s = Σ ‖u_i − ū‖², b_s = Σ (u_i − ū)ᵀ (v_i − v̄), summed centred to
  // avoid cancellation.
  Mat3 rotation_sum = Mat3::Zero();
  double a_sum = 0.0;
  std::vector<Vec3> u(n), v(n);
  Vec3 u_mean = Vec3::Zero(), v_mean = Vec3::Zero();
  double A22 = 0.0;
  for (size_t k = 0; k < n; ++k) {
    const FrameState local = ToState(cluster.local[k]);
    FrameState global = ToState(globals[cluster.frames[k]]);
    if (!cluster.duals.empty()) {
      const CopyDual& dual = cluster.duals[k];
      global = {global.R - dual.R, global.t - dual.t, global.a - dual.a,
                global.b - dual.b};
    }
    rotation_sum += local.R.transpose() * global.R;
    a_sum += global.a - local.a;
    u[k] = local.R.transpose() * local.t;
    v[k] = local.R.transpose() * global.t;
    u_mean += u[k] / static_cast<double>(n);
    v_mean += v[k] / static_cast<double>(n);
    A22 += u[k].squaredNorm();
  }
  double A_s = 0.0, b_s = 0.0;
  for (size_t k = 0; k < n; ++k) {
    A_s += (u[k] - u_mean).squaredNorm();
    b_s += (u[k] - u_mean).dot(v[k] - v_mean);
  }
  double s_tilde = 1.0;
  if (n < 2 || A_s <= scale_tolerance * A22) {
    update.degenerate = true;
  } else {
    s_tilde = b_s / A_s;  // eq. (36)
    update.solved_s_tilde = s_tilde;
    if (!(s_tilde > 0.0)) {
      update.scale_fallback = true;
      s_tilde = 1.0;
    }
  }
  Gauge& gauge = update.gauge;
  gauge.R_tilde = ProjectToSO3(rotation_sum);      // eq. (26)
  gauge.a_tilde = a_sum / static_cast<double>(n);  // eq. (27)
  gauge.s_tilde = s_tilde;
  gauge.t_tilde = v_mean - s_tilde * u_mean;  // eq. (37)
  return update;
}

ConsensusResult RunConsensus(const ConsensusOptions& options,
                             const std::vector<ClusterCopies>& clusters,
                             int64_t num_frames) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("RunConsensus: " + why);
  }
  if (num_frames < 0) {
    throw std::invalid_argument("RunConsensus: negative frame count");
  }
  ConsensusResult result;
  result.globals.assign(num_frames, ToFrameParameters(SE3(), 0.0, 0.0));
  result.gauges.assign(clusters.size(), Gauge::Identity());
  if (!options.gauge) {
    UpdateGlobals(clusters, result.gauges, &result.globals);  // eq. (10)
    result.num_rounds = 1;
    return result;
  }
  for (int round = 0; round < options.max_inner_iterations; ++round) {
    UpdateGlobals(clusters, result.gauges, &result.globals);
    ++result.num_rounds;
    result.num_degenerate_clusters = 0;
    for (size_t l = 0; l < clusters.size(); ++l) {
      const GaugeUpdate update =
          UpdateGauge(clusters[l], result.globals, options.scale_tolerance);
      result.gauges[l] = update.gauge;
      result.num_degenerate_clusters += update.degenerate ? 1 : 0;
      result.num_scale_fallbacks += update.scale_fallback ? 1 : 0;
    }
  }
  return result;
}

}  // namespace dpba
