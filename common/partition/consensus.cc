#include "common/partition/consensus.h"

#include <cmath>

#include "common/util/options.h"

namespace dpba {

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

}  // namespace dpba
