// The central photometric bundle adjustment (pba, paper sec. 3.4 and 5):
// all frames, points and observations of a map in one problem with weight
// 1 and no penalties, solved by LM until convergence ("for our central pba
// we let LM converge", sec. 5): the native solver's LM or Ceres' LM, both
// with Ceres' projected line search along steps that the bounds on d_q
// clip.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/geometry/image.h"
#include "common/map/map.h"
#include "common/photometric/map_problem.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"

namespace dpba {

// Config section `pba`. Tolerances are Ceres' defaults, with its meaning:
// stop when |Δcost| / cost < function_tolerance, when the max-norm of the
// projected gradient < gradient_tolerance, or when the step is smaller than
// parameter_tolerance × (|x| + parameter_tolerance).
// Coarse to fine (`pba.pyramid`): the solve runs on an image pyramid,
// coarsest level first, each level l with the images at 1/2^l of the
// resolution (Image::HalfResolution), the camera at that level
// (Camera::AtLevel), the host pixels mapped alike and DSO's pattern in the
// level's pixels, the state (poses, a, b, d_q: all independent of the
// resolution) carried to the next level. A coarse level sees a start some
// pixels off as a fraction of them, widening the basin of eq. (1).
// Re-association (reassociation_threshold > 0), as LDSO and COLMAP filter
// observations between BA rounds: before the full level, at the state the
// coarse levels reached (the start with levels 1), an observation whose
// pattern pixels cost more than ρ(reassociation_threshold) each on average
// (eq. 2's Huber norm, capped at photometric.outlier_threshold; the valid
// pixels at full resolution) is dropped from the map, an occlusion or a
// wrong match.
struct PyramidOptions {
  int levels = 1;  // >= 1; 1: full resolution only
  // LM iterations on each coarser level, >= 1 (the full level takes
  // pba.max_iterations); each level stops on pba's tolerances too.
  int coarse_max_iterations = 40;
  // Grey levels, >= 0 and below photometric.outlier_threshold when that is
  // on (no pixel costs more); 0: off.
  double reassociation_threshold = 0.0;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("levels", &levels,
      "image pyramid levels, the coarsest solved first, >= 1; 1: full "
      "resolution only");
    v("coarse_max_iterations", &coarse_max_iterations,
      "LM iterations on each level coarser than the full one, >= 1");
    v("reassociation_threshold", &reassociation_threshold,
      "grey levels, >= 0, below photometric.outlier_threshold when it is on; "
      "before the full level, drop the observations whose pattern pixels "
      "cost more than the Huber norm of this residual on average; 0: off");
  }
  bool Check(std::string* why) const;
};

struct PbaOptions {
  int max_iterations = 100;                  // LM iterations, >= 1
  double function_tolerance = 1e-6;          // relative cost change, >= 0
  double gradient_tolerance = 1e-10;         // max-norm of the gradient, >= 0
  double parameter_tolerance = 1e-8;         // relative step size, >= 0
  double initial_trust_region_radius = 1e4;  // 1/λ, > 0 (Ceres' default)
  LmSolverOptions lm;  // its keys in place: pba.num_threads, pba.solver, ...
  PyramidOptions pyramid;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_iterations", &max_iterations, "LM iterations, >= 1");
    v("function_tolerance", &function_tolerance,
      "relative cost change that stops LM, >= 0");
    v("gradient_tolerance", &gradient_tolerance,
      "max-norm of the gradient that stops LM, >= 0");
    v("parameter_tolerance", &parameter_tolerance,
      "relative step size that stops LM, >= 0");
    v("initial_trust_region_radius", &initial_trust_region_radius,
      "initial LM trust-region radius 1/lambda, > 0");
    lm.VisitFields(v);
    v("pyramid", &pyramid, "coarse-to-fine image pyramid");
  }
  bool Check(std::string* why) const;
};

// One coarse level's solve.
struct PbaLevelResult {
  int level = 0;  // images at 1/2^level of the resolution
  PhotometricSolveSummary summary;
};

struct PbaResult {
  PhotometricSolveSummary summary;            // the full level's, eq. (1) units
  std::vector<PbaLevelResult> coarse_levels;  // coarsest first
  int64_t num_frames = 0;
  int64_t num_points = 0;
  int64_t num_observations = 0;  // the full level's
  // Dropped by the re-association before the full level.
  int64_t num_observations_dropped = 0;
  // Inverse distances below min_inv_dist raised to it when the problem was
  // built.
  int64_t num_inv_dist_raised = 0;
  // The native solver's structure build, once (0 for Ceres, which
  // preprocesses in its Solve: summary.preprocessor_seconds).
  double structure_seconds = 0.0;
};

// Called after every LM iteration (iteration 0 is the initial state) with
// the iteration record and the problem at its current state.
using PbaIterationCallback = PhotometricIterationCallback;

// Builds the central problem of `map` (images[k] belongs to map->frames[k]),
// solves it, and, when the solution is usable (summary.IsSolutionUsable()),
// writes the refined poses, a, b and inverse distances back into `map`;
// otherwise `map` is unchanged. With pyramid levels > 1 the coarser levels
// are solved first, each one's usable state carried on (a level without a
// usable solution leaves the state as it was); the re-association then
// removes the observations it drops from `map`. Logs one INFO line per LM
// iteration with its progress. on_iteration (may be empty) is called on the
// full level's iterations. Throws std::invalid_argument on
// failed options (a reassociation_threshold at or above an outlier
// threshold that is on), an image count mismatch, an observation that names
// an unknown point or frame, or an inverse distance that is not positive.
PbaResult RunPba(const PbaOptions& options,
                 const PhotometricOptions& photometric_options,
                 const std::vector<Image>& images, Map* map,
                 const PbaIterationCallback& on_iteration = {});

}  // namespace dpba
