// One timed pass of CostFunction::Evaluate over photometric residual blocks,
// shared by the benchmarks.
#pragma once

#include <chrono>
#include <cstddef>
#include <vector>

#include <ceres/cost_function.h>

#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_residual.h"
#include "common/util/timer.h"

namespace dpba {

// Seconds for one pass over the blocks `order` (indices into costs and
// observations), with or without Jacobians. Adds residual and Jacobian
// entries to *checksum so that the evaluations are not optimised away.
inline double TimeEvaluatePass(
    const std::vector<const ceres::CostFunction*>& costs,
    const std::vector<PhotometricObservation>& observations,
    const std::vector<FrameParameters>& frames,
    const std::vector<double>& inv_dist, const std::vector<size_t>& order,
    bool with_jacobians, double* checksum) {
  double residuals[kPatternSize];
  double J_host[kPatternSize * kFrameAmbientSize];
  double J_target[kPatternSize * kFrameAmbientSize];
  double J_inv_dist[kPatternSize];
  double* jacobians[3] = {J_host, J_target, J_inv_dist};
  double sum = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (size_t n : order) {
    const PhotometricObservation& obs = observations[n];
    const double* parameters[3] = {frames[obs.host].data(),
                                   frames[obs.target].data(),
                                   &inv_dist[obs.point]};
    costs[n]->Evaluate(parameters, residuals,
                       with_jacobians ? jacobians : nullptr);
    sum += residuals[0] + (with_jacobians ? J_host[0] + J_inv_dist[7] : 0.0);
  }
  const double seconds = SecondsSince(start);
  *checksum += sum;
  return seconds;
}

}  // namespace dpba
