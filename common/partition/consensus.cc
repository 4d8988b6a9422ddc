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

}  // namespace dpba
