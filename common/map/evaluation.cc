#include "common/map/evaluation.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "common/util/enum_names.h"
#include "common/util/options.h"

namespace dpba {
namespace {

struct PairIndices {
  size_t groundtruth;
  size_t estimate;
};

// For each stamp of `queries`, the index of the nearest stamp in `targets`
// (the lowest index among equally near ones), if it is within max_diff.
// Returns (query index, target index) pairs in query order.
std::vector<std::pair<size_t, size_t>> NearestStampMatches(
    const std::vector<TimedPose>& queries,
    const std::vector<TimedPose>& targets, double max_diff) {
  // Targets sorted by (stamp, index): the first entry of a run of equal
  // stamps has the lowest index.
  std::vector<size_t> order(targets.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return targets[a].timestamp < targets[b].timestamp ||
           (targets[a].timestamp == targets[b].timestamp && a < b);
  });
  const auto stamp_less = [&](size_t index, double stamp) {
    return targets[index].timestamp < stamp;
  };

  std::vector<std::pair<size_t, size_t>> matches;
  for (size_t q = 0; q < queries.size(); ++q) {
    const double stamp = queries[q].timestamp;
    // Candidates: the first of the smallest stamps >= stamp, and the first
    // of the largest stamps < stamp.
    const auto upper =
        std::lower_bound(order.begin(), order.end(), stamp, stamp_less);
    size_t best = targets.size();
    double best_diff = 0.0;
    const auto consider = [&](size_t index) {
      const double diff = std::abs(targets[index].timestamp - stamp);
      if (best == targets.size() || diff < best_diff ||
          (diff == best_diff && index < best)) {
        best = index;
        best_diff = diff;
      }
    };
    if (upper != order.end()) consider(*upper);
    if (upper != order.begin()) {
      const double below = targets[*(upper - 1)].timestamp;
      consider(*std::lower_bound(order.begin(), upper, below, stamp_less));
    }
    if (best != targets.size() && best_diff <= max_diff) {
      matches.emplace_back(q, best);
    }
  }
  return matches;
}

// The association of evo's sync.associate_trajectories: every stamp of the
// shorter trajectory (the estimate when both have the same length) is paired
// with its nearest stamp in the longer one. A stamp of the longer trajectory
// may be used by several pairs.
std::vector<PairIndices> Associate(const std::vector<TimedPose>& groundtruth,
                                   const std::vector<TimedPose>& estimate,
                                   double max_diff) {
  std::vector<PairIndices> pairs;
  if (estimate.size() > groundtruth.size()) {
    for (const auto& [gt, est] :
         NearestStampMatches(groundtruth, estimate, max_diff)) {
      pairs.push_back({gt, est});
    }
  } else {
    for (const auto& [est, gt] :
         NearestStampMatches(estimate, groundtruth, max_diff)) {
      pairs.push_back({gt, est});
    }
  }
  return pairs;
}

}  // namespace

std::string ToString(Alignment alignment) {
  switch (alignment) {
    case Alignment::kSim3:
      return "sim3";
    case Alignment::kSE3:
      return "se3";
  }
  return "unknown";
}

bool FromString(const std::string& name, Alignment* alignment) {
  return EnumFromName(name, {Alignment::kSim3, Alignment::kSE3}, alignment);
}

bool AteOptions::Check(std::string* why) const {
  return CheckField(
      std::isfinite(max_time_difference) && max_time_difference > 0.0,
      "max_time_difference", "a positive number of seconds",
      max_time_difference, why);
}

AteResult ComputeAte(const std::vector<TimedPose>& groundtruth,
                     const std::vector<TimedPose>& estimate,
                     const AteOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw std::invalid_argument("AteOptions: " + why);

  const std::vector<PairIndices> pairs =
      Associate(groundtruth, estimate, options.max_time_difference);
  if (pairs.size() < 3) {
    throw std::invalid_argument(
        "ComputeAte: " + std::to_string(pairs.size()) + " pose pairs within " +
        std::to_string(options.max_time_difference) + " s (of " +
        std::to_string(estimate.size()) + " estimated, " +
        std::to_string(groundtruth.size()) +
        " ground-truth poses); at least 3 are needed");
  }

  std::vector<Vec3> world_position_gt;
  std::vector<Vec3> world_position_est;
  world_position_gt.reserve(pairs.size());
  world_position_est.reserve(pairs.size());
  for (const PairIndices& pair : pairs) {
    world_position_gt.push_back(
        groundtruth[pair.groundtruth].world_from_cam.translation);
    world_position_est.push_back(
        estimate[pair.estimate].world_from_cam.translation);
  }

  AteResult result;
  result.num_pairs = pairs.size();
  result.groundtruth_from_estimate =
      UmeyamaAlignment(world_position_est, world_position_gt,
                       options.alignment == Alignment::kSim3);

  // Position errors after alignment; their RMSE is eq. (14).
  std::vector<double> errors;
  errors.reserve(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    errors.push_back((world_position_gt[i] -
                      result.groundtruth_from_estimate * world_position_est[i])
                         .norm());
  }
  const double n = static_cast<double>(errors.size());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  result.rmse = std::sqrt(sum_sq / n);
  result.mean = sum / n;
  double sum_sq_dev = 0.0;
  for (double e : errors) sum_sq_dev += (e - result.mean) * (e - result.mean);
  result.std = std::sqrt(sum_sq_dev / n);  // population std, as evo reports

  std::sort(errors.begin(), errors.end());
  const size_t mid = errors.size() / 2;
  result.median = errors.size() % 2 == 1
                      ? errors[mid]
                      : 0.5 * (errors[mid - 1] + errors[mid]);
  result.min = errors.front();
  result.max = errors.back();
  return result;
}

}  // namespace dpba
