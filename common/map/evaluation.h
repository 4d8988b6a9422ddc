// Absolute trajectory error (paper eq. 14): nearest-timestamp association,
// Umeyama alignment in Sim(3) or SE(3), statistics of position errors.
#pragma once

#include <string>
#include <vector>

#include "common/map/map.h"

namespace dpba {

enum class Alignment { kSim3, kSE3 };
std::string ToString(Alignment alignment);  // "sim3" | "se3"
bool FromString(const std::string& name, Alignment* alignment);

struct AteOptions {
  Alignment alignment = Alignment::kSim3;  // eq. (14) aligns in Sim(3)
  double max_time_difference = 0.01;       // s, as evo's default; > 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("align", &alignment, "ATE alignment: sim3 (eq. 14) or se3");
    v("max_time_difference", &max_time_difference,
      "s, largest timestamp gap when pairing poses with ground truth");
  }
  bool Check(std::string* why) const;
};

struct AteResult {
  size_t num_pairs = 0;
  double rmse = 0.0;  // m
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  Sim3 groundtruth_from_estimate;  // the alignment found
};

// Pairs each stamp of the shorter trajectory (the estimate on a tie) with
// the nearest stamp of the other within max_time_difference, as evo does.
// Throws std::invalid_argument with fewer than 3 pairs.
AteResult ComputeAte(const std::vector<TimedPose>& groundtruth,
                     const std::vector<TimedPose>& estimate,
                     const AteOptions& options);

}  // namespace dpba
