// Sim(3) pose-graph optimisation over the keyframes (paper sec. 3.1): the
// odometry edges between consecutive frames (in timestamp order) and the
// measured loop edges of loops.csv correct the accumulated drift in
// rotation, translation and scale; each keyframe's corrected scale then
// rescales the inverse distances of the points it hosts.
#pragma once

#include <string>
#include <vector>

#include "common/map/map.h"

namespace dpba {

// The weights are per-component square-root information of an edge
// residual r = (Log_SO3(R_e), t_e, log s_e) of the error
// E = Z_ab^-1 S_a^-1 S_b, with Z_ab the measured pose of b in the frame of a:
// rotation in rad, translation in the local units of the frames (the
// odometry's units), scale as a log-ratio.
struct PgoOptions {
  bool enabled = true;       // false when the input map is already corrected
  int max_iterations = 100;  // LM iterations, > 0
  int num_threads = 1;       // Ceres threads, > 0
  double odometry_rotation_weight = 1.0;     // 1/rad, > 0
  double odometry_translation_weight = 1.0;  // 1/unit, > 0
  double odometry_scale_weight = 1.0;        // 1/log-ratio, > 0
  double loop_rotation_weight = 1.0;         // 1/rad, > 0
  double loop_translation_weight = 1.0;      // 1/unit, > 0
  double loop_scale_weight = 1.0;            // 1/log-ratio, > 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("enabled", &enabled,
      "run Sim(3) pose-graph optimisation when the map has measured loops");
    v("max_iterations", &max_iterations, "LM iterations, > 0");
    v("num_threads", &num_threads, "Ceres threads, > 0");
    v("odometry_rotation_weight", &odometry_rotation_weight,
      "1/rad, sqrt-information of odometry rotation residuals, > 0");
    v("odometry_translation_weight", &odometry_translation_weight,
      "1/unit, sqrt-information of odometry translation residuals, > 0");
    v("odometry_scale_weight", &odometry_scale_weight,
      "sqrt-information of odometry log-scale residuals, > 0");
    v("loop_rotation_weight", &loop_rotation_weight,
      "1/rad, sqrt-information of loop rotation residuals, > 0");
    v("loop_translation_weight", &loop_translation_weight,
      "1/unit, sqrt-information of loop translation residuals, > 0");
    v("loop_scale_weight", &loop_scale_weight,
      "sqrt-information of loop log-scale residuals, > 0");
  }
  bool Check(std::string* why) const;
};

struct PgoResult {
  bool ran = false;            // true when the map was corrected
  std::string skipped_reason;  // why not, when ran and failed are false
  // The solver found no usable solution; the map is unchanged.
  bool failed = false;
  int num_odometry_edges = 0;
  int num_loop_edges = 0;  // measured loop edges used
  // Σ ||r||² of the weighted edge residuals (twice Ceres' ½ Σ ||r||²), at
  // the start and at the state kept.
  double initial_sum_of_squares = 0.0;
  double final_sum_of_squares = 0.0;
  int iterations = 0;
  double time_s = 0.0;         // wall time of the solve
  std::string termination;     // Ceres' termination type, e.g. CONVERGENCE
  std::string solver_message;  // Ceres termination message
  // Corrected scale s_i' per entry of map.frames (same order); the first
  // frame in time keeps 1. Empty when ran is false.
  std::vector<double> scale_per_frame;
};

// Optimises the world_from_cam Sim(3) S_i of every frame, starting from the
// SE(3) poses with scale 1 and holding the first frame in time fixed
// (gauge). Writes back cam_from_world = (R_i', t_i')^-1 and rescales every
// point hosted in frame i by inv_dist_host /= s_i', so that each point keeps
// its corrected world position S_i' (bearing / inv_dist_host). The stage is
// skipped (map unchanged) when disabled or when no loop edge carries a
// measurement; when the solver finds no usable solution the map is unchanged
// and the result says `failed`. Throws
// std::invalid_argument on invalid options, loop edges or point hosts naming
// unknown frames, a self-loop, or a non-positive loop scale (before any
// change to the map). Rebuilds the map's index.
PgoResult RunPoseGraphOptimization(const PgoOptions& options, Map* map);

}  // namespace dpba
