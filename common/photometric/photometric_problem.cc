#include "common/photometric/photometric_problem.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <ceres/autodiff_cost_function.h>
#include <ceres/iteration_callback.h>
#include <ceres/ordered_groups.h>
#include <ceres/sized_cost_function.h>
#include <ceres/solver.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/geometry/geometry.h"
#include "common/photometric/native_solver.h"
#include "common/util/enum_names.h"
#include "common/util/options.h"
#include "common/util/timer.h"

namespace dpba {
namespace {

// sqrt(ρ/2) of the penalty residuals (file comment of the header).
struct PenaltyScales {
  explicit PenaltyScales(const PenaltyWeights& rho)
      : rotation(std::sqrt(0.5 * rho.rotation)),
        translation(std::sqrt(0.5 * rho.translation)),
        a(std::sqrt(0.5 * rho.a)),
        b(std::sqrt(0.5 * rho.b)) {}
  double rotation, translation, a, b;
};

// The 14 penalty residuals for a local frame block x (9 ambient values):
// rows 0-8 the row-major entries of R^l - R, then t, a, b.
template <typename T>
void PenaltyResiduals(const FramePenalty& penalty, const T* x, T* residuals) {
  using Mat3T = Eigen::Matrix<T, 3, 3, Eigen::RowMajor>;
  const PenaltyScales s(penalty.rho);
  const Mat3T R_local =
      Eigen::Map<const Eigen::Quaternion<T>>(x).toRotationMatrix();
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R_global =
      Eigen::Map<const Quat>(penalty.global.data()).toRotationMatrix();
  for (int k = 0; k < 9; ++k) {
    residuals[k] = s.rotation * (R_local.data()[k] - R_global.data()[k]);
  }
  for (int k = 0; k < 3; ++k) {
    residuals[9 + k] = s.translation * (x[4 + k] - penalty.global[4 + k]);
  }
  residuals[12] = s.a * (x[7] - penalty.global[7]);
  residuals[13] = s.b * (x[8] - penalty.global[8]);
}

// Analytic Jacobian in FrameManifold's tangent: with R^l ← ExpSO3(δω) R^l,
// ∂R^l/∂δω_k = [e_k]_× R^l; t, a, b enter linearly; the ninth column is 0.
class FramePenaltyCostFunction final
    : public ceres::SizedCostFunction<kPenaltyResiduals, kFrameAmbientSize> {
 public:
  explicit FramePenaltyCostFunction(const FramePenalty* penalty)
      : penalty_(penalty) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* x = parameters[0];
    PenaltyResiduals(*penalty_, x, residuals);
    if (jacobians == nullptr || jacobians[0] == nullptr) return true;
    Eigen::Map<Eigen::Matrix<double, kPenaltyResiduals, kFrameAmbientSize,
                             Eigen::RowMajor>>
        J(jacobians[0]);
    J.setZero();
    const PenaltyScales s(penalty_->rho);
    const Mat3 R_local = Eigen::Map<const Quat>(x).toRotationMatrix();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> dR =
          Hat(Vec3::Unit(k)) * R_local;
      for (int e = 0; e < 9; ++e) J(e, k) = s.rotation * dR.data()[e];
      J(9 + k, 3 + k) = s.translation;
    }
    J(12, 6) = s.a;
    J(13, 7) = s.b;
    return true;
  }

 private:
  const FramePenalty* penalty_;
};

struct FramePenaltyAutoDiffCost {
  explicit FramePenaltyAutoDiffCost(const FramePenalty* penalty)
      : penalty(penalty) {}
  template <typename T>
  bool operator()(const T* x, T* residuals) const {
    PenaltyResiduals(*penalty, x, residuals);
    return true;
  }
  const FramePenalty* penalty;
};

bool ValidWeights(const PenaltyWeights& rho) {
  for (double w : {rho.rotation, rho.translation, rho.a, rho.b}) {
    if (!(std::isfinite(w) && w >= 0.0)) return false;
  }
  return true;
}

void NormaliseQuaternion(FrameParameters* frame) {
  Eigen::Map<Quat>(frame->data()).normalize();
}

[[noreturn]] void Invalid(const std::string& what) {
  throw std::invalid_argument("PhotometricProblem: " + what);
}

// inv_dist of point q, raised to min_inv_dist (counted in *num_raised);
// throws std::invalid_argument naming q when it is not positive and finite.
double CheckedInvDist(size_t q, double inv_dist, double min_inv_dist,
                      int64_t* num_raised) {
  if (!(std::isfinite(inv_dist) && inv_dist > 0.0)) {
    Invalid("point " + std::to_string(q) + ": inverse distance " +
            std::to_string(inv_dist) + " is not a positive finite number");
  }
  if (inv_dist >= min_inv_dist) return inv_dist;
  ++*num_raised;
  return min_inv_dist;
}

// Records the iterations, counts successful steps and stops after
// max_successful of them; forwards each record to the caller.
class SolveMonitor final : public ceres::IterationCallback {
 public:
  SolveMonitor(const PhotometricProblem& problem, int max_successful,
               const PhotometricIterationCallback& on_iteration,
               PhotometricSolveSummary* summary)
      : problem_(problem),
        max_successful_(max_successful),
        on_iteration_(on_iteration),
        summary_(summary),
        cpu_start_(ProcessCpuSeconds()) {}

  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& iteration) override {
    PhotometricIterationRecord record;
    record.iteration = iteration.iteration;
    record.time_seconds = iteration.cumulative_time_in_seconds;
    record.cpu_seconds = ProcessCpuSeconds() - cpu_start_;
    record.step_norm = iteration.step_norm;
    record.successful = iteration.iteration > 0 && iteration.step_is_successful;
    // Ceres reports the rejected candidate's cost for a rejected step; the
    // state, and so its cost, is the last accepted one. Ceres' cost includes
    // its fixed cost (the penalties of constant frames, constant blocks).
    record.candidate_cost = 2.0 * iteration.cost;
    if (iteration.iteration == 0 || record.successful) {
      current_cost_ = record.candidate_cost;
    }
    record.cost = current_cost_;
    record.trust_region_radius = iteration.trust_region_radius;
    if (record.successful) {
      // The step was computed with the radius before this iteration's update.
      const double lambda = 1.0 / previous_radius_;
      ++summary_->num_successful_iterations;
      summary_->last_successful_lambda = lambda;
      summary_->min_successful_lambda =
          summary_->num_successful_iterations == 1
              ? lambda
              : std::min(summary_->min_successful_lambda, lambda);
    }
    previous_radius_ = iteration.trust_region_radius;
    summary_->iterations.push_back(record);
    if (on_iteration_) on_iteration_(record, problem_);
    if (max_successful_ > 0 &&
        summary_->num_successful_iterations >= max_successful_) {
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const PhotometricProblem& problem_;
  const int max_successful_;
  const PhotometricIterationCallback& on_iteration_;
  PhotometricSolveSummary* summary_;
  double cpu_start_;
  double previous_radius_ = 0.0;
  double current_cost_ = 0.0;  // eq. (9) at the current state
};

}  // namespace

std::string ToString(PhotometricSolver solver) {
  return solver == PhotometricSolver::kNative ? "native" : "ceres";
}

bool FromString(const std::string& name, PhotometricSolver* solver) {
  return EnumFromName(
      name, {PhotometricSolver::kNative, PhotometricSolver::kCeres}, solver);
}

std::string ToString(LinearSolver solver) {
  return solver == LinearSolver::kSparseSchur ? "sparse_schur"
                                              : "iterative_schur";
}

bool FromString(const std::string& name, LinearSolver* solver) {
  return EnumFromName(
      name, {LinearSolver::kSparseSchur, LinearSolver::kIterativeSchur},
      solver);
}

std::string ToString(SparseLibrary library) {
  return library == SparseLibrary::kEigen ? "eigen" : "suite_sparse";
}

bool FromString(const std::string& name, SparseLibrary* library) {
  return EnumFromName(
      name, {SparseLibrary::kEigen, SparseLibrary::kSuiteSparse}, library);
}

double FramePenaltyCost(const FramePenalty& penalty,
                        const FrameParameters& local) {
  double residuals[kPenaltyResiduals];
  PenaltyResiduals(penalty, local.data(), residuals);
  double cost = 0.0;
  for (double f : residuals) cost += f * f;
  return cost;
}

double TotalPenaltyCost(const std::vector<FramePenalty>& penalties,
                        const std::vector<FrameParameters>& frames) {
  double cost = 0.0;
  for (const FramePenalty& penalty : penalties) {
    cost += FramePenaltyCost(penalty, frames[penalty.frame]);
  }
  return cost;
}

ceres::CostFunction* CreateFramePenaltyCostFunction(
    const FramePenalty* penalty, PhotometricJacobians jacobians) {
  if (jacobians == PhotometricJacobians::kAnalytic) {
    return new FramePenaltyCostFunction(penalty);
  }
  return new ceres::AutoDiffCostFunction<FramePenaltyAutoDiffCost,
                                         kPenaltyResiduals, kFrameAmbientSize>(
      new FramePenaltyAutoDiffCost(penalty));
}

bool LinearSystemOptions::Check(std::string* why) const {
  return CheckField(num_threads >= 1, "num_threads", ">= 1", num_threads, why);
}

bool LmSolverOptions::Check(std::string* why) const {
  return linear_system.Check(why) &&
         CheckField(std::isfinite(min_inv_dist) && min_inv_dist > 0.0,
                    "min_inv_dist", "> 0 and finite", min_inv_dist, why);
}

bool PhotometricSolveOptions::Check(std::string* why) const {
  return CheckField(max_iterations >= 1, "max_iterations", ">= 1",
                    max_iterations, why) &&
         CheckField(max_successful_iterations >= 0, "max_successful_iterations",
                    ">= 0", max_successful_iterations, why) &&
         CheckField(std::isfinite(initial_trust_region_radius) &&
                        initial_trust_region_radius > 0.0,
                    "initial_trust_region_radius", "> 0",
                    initial_trust_region_radius, why) &&
         CheckField(function_tolerance >= 0.0, "function_tolerance", ">= 0",
                    function_tolerance, why) &&
         CheckField(gradient_tolerance >= 0.0, "gradient_tolerance", ">= 0",
                    gradient_tolerance, why) &&
         CheckField(parameter_tolerance >= 0.0, "parameter_tolerance", ">= 0",
                    parameter_tolerance, why) &&
         linear_system.Check(why);
}

int64_t PreparePhotometricProblemData(PhotometricProblemData* data,
                                      const std::vector<const Image*>& images,
                                      double min_inv_dist) {
  if (!(std::isfinite(min_inv_dist) && min_inv_dist > 0.0)) {
    Invalid("min_inv_dist must be > 0");
  }
  const auto num_frames = static_cast<int64_t>(data->frames.size());
  const auto num_points = static_cast<int64_t>(data->inv_dist.size());
  if (images.size() != data->frames.size()) {
    Invalid("need one image pointer per frame");
  }
  if (data->point_hosts.size() != data->inv_dist.size() ||
      data->patches.size() != data->inv_dist.size()) {
    Invalid("point_hosts, patches and inv_dist differ in size");
  }
  for (int64_t host : data->point_hosts) {
    if (host < 0 || host >= num_frames) Invalid("point host out of range");
  }
  for (size_t n = 0; n < data->observations.size(); ++n) {
    const PhotometricObservation& obs = data->observations[n];
    if (obs.point < 0 || obs.point >= num_points || obs.target < 0 ||
        obs.target >= num_frames || obs.host != data->point_hosts[obs.point] ||
        obs.host == obs.target || images[obs.target] == nullptr ||
        !(std::isfinite(obs.weight) && obs.weight > 0.0)) {
      Invalid("observation " + std::to_string(n) +
              ": index out of range, host mismatch, host == target, no "
              "target image or weight <= 0");
    }
  }
  std::vector<bool> has_penalty(data->frames.size(), false);
  for (FramePenalty& penalty : data->penalties) {
    if (penalty.frame < 0 || penalty.frame >= num_frames ||
        has_penalty[penalty.frame] || !ValidWeights(penalty.rho) ||
        !IsFinite(penalty.global)) {
      Invalid(
          "penalty frame out of range or repeated, a weight < 0 or a global "
          "that is not finite");
    }
    has_penalty[penalty.frame] = true;
    NormaliseQuaternion(&penalty.global);
  }
  for (int64_t frame : data->constant_frames) {
    if (frame < 0 || frame >= num_frames)
      Invalid("constant frame out of range");
  }
  for (size_t i = 0; i < data->frames.size(); ++i) {
    if (!IsFinite(data->frames[i])) {
      Invalid("frame " + std::to_string(i) + " is not finite");
    }
    NormaliseQuaternion(&data->frames[i]);
  }
  int64_t num_raised = 0;
  for (size_t q = 0; q < data->inv_dist.size(); ++q) {
    data->inv_dist[q] =
        CheckedInvDist(q, data->inv_dist[q], min_inv_dist, &num_raised);
  }
  return num_raised;
}

PhotometricProblem::PhotometricProblem(PhotometricProblemData data,
                                       std::vector<const Image*> images,
                                       const PhotometricOptions& options,
                                       double min_inv_dist,
                                       PhotometricSolver solver,
                                       const PhotometricCostFactory& make_cost)
    : data_(std::move(data)),
      images_(std::move(images)),
      options_(options),
      min_inv_dist_(min_inv_dist),
      solver_(solver) {
  std::string why;
  if (!options_.Check(&why)) Invalid("PhotometricOptions: " + why);
  if (make_cost && (solver_ != PhotometricSolver::kCeres ||
                    options_.jacobians != PhotometricJacobians::kAnalytic)) {
    Invalid(
        "a replacement cost function needs the Ceres solver and the analytic "
        "frame manifold");
  }
  if (solver_ == PhotometricSolver::kNative &&
      options_.jacobians != PhotometricJacobians::kAnalytic) {
    Invalid("the native solver needs the analytic Jacobians");
  }
  num_inv_dist_raised_ =
      PreparePhotometricProblemData(&data_, images_, min_inv_dist_);

  targets_.reserve(images_.size());
  for (const Image* image : images_) {
    targets_.emplace_back(&data_.camera, image, options_);
  }
  if (solver_ == PhotometricSolver::kNative) {
    native_ = std::make_unique<NativeSolver>(&data_, &targets_, min_inv_dist_);
    return;
  }
  manifold_.reset(CreateFrameManifold(options_.jacobians));

  // The problem owns the cost functions: Ceres' ownership would keep a map
  // entry per block.
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.enable_fast_removal = false;
  // The data is validated above.
  problem_options.disable_all_safety_checks = true;
  problem_ = std::make_unique<ceres::Problem>(problem_options);

  frame_in_problem_.assign(data_.frames.size(), false);
  point_in_problem_.assign(data_.inv_dist.size(), false);
  auto add_frame = [this](int64_t i) {
    if (frame_in_problem_[i]) return;
    problem_->AddParameterBlock(data_.frames[i].data(), kFrameAmbientSize,
                                manifold_.get());
    frame_in_problem_[i] = true;
  };
  for (const PhotometricObservation& obs : data_.observations) {
    add_frame(obs.host);
    add_frame(obs.target);
    double* inv_dist = &data_.inv_dist[obs.point];
    if (!point_in_problem_[obs.point]) {
      problem_->AddParameterBlock(inv_dist, 1);
      problem_->SetParameterLowerBound(inv_dist, 0, min_inv_dist_);
      point_in_problem_[obs.point] = true;
    }
    const HostPatch* patch = &data_.patches[obs.point];
    const PhotometricTarget* target = &targets_[obs.target];
    ceres::CostFunction* cost_function;
    if (make_cost) {
      cost_function = owned_costs_.emplace_back(make_cost(obs)).get();
    } else if (options_.jacobians == PhotometricJacobians::kAnalytic) {
      cost_function = &analytic_costs_.emplace_back(patch, target, obs.weight);
    } else {
      cost_function = owned_costs_
                          .emplace_back(CreatePhotometricCostFunction(
                              patch, target, obs.weight, options_.jacobians))
                          .get();
    }
    problem_->AddResidualBlock(cost_function, nullptr,
                               data_.frames[obs.host].data(),
                               data_.frames[obs.target].data(), inv_dist);
  }
  for (const FramePenalty& penalty : data_.penalties) {
    add_frame(penalty.frame);
    ceres::CostFunction* cost_function =
        owned_costs_
            .emplace_back(
                CreateFramePenaltyCostFunction(&penalty, options_.jacobians))
            .get();
    problem_->AddResidualBlock(cost_function, nullptr,
                               data_.frames[penalty.frame].data());
  }
  for (int64_t frame : data_.constant_frames) {
    if (frame_in_problem_[frame]) {
      problem_->SetParameterBlockConstant(data_.frames[frame].data());
    }
  }
}

PhotometricProblem::~PhotometricProblem() = default;

PhotometricSolveSummary PhotometricProblem::Solve(
    const PhotometricSolveOptions& options,
    const PhotometricIterationCallback& on_iteration) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PhotometricSolveOptions: " + why);
  }
  if (native_) {
    PhotometricSolveSummary summary =
        native_->Solve(options, [&](const PhotometricIterationRecord& record) {
          if (on_iteration) on_iteration(record, *this);
        });
    if (options.count_invalid_pixels) {
      const PhotometricCost final_cost =
          EvaluateCost(options.linear_system.num_threads);
      summary.num_out_of_image = final_cost.num_out_of_image;
      summary.num_behind_camera = final_cost.num_behind_camera;
    }
    return summary;
  }
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type =
      options.linear_system.linear_solver == LinearSolver::kSparseSchur
          ? ceres::SPARSE_SCHUR
          : ceres::ITERATIVE_SCHUR;
  solver_options.preconditioner_type = ceres::SCHUR_JACOBI;
  solver_options.sparse_linear_algebra_library_type =
      options.linear_system.sparse_library == SparseLibrary::kEigen
          ? ceres::EIGEN_SPARSE
          : ceres::SUITE_SPARSE;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.initial_trust_region_radius =
      options.initial_trust_region_radius;
  solver_options.num_threads = options.linear_system.num_threads;
  solver_options.update_state_every_iteration = true;
  // LM's damping is Marquardt's diag(JᵀJ), which makes the step invariant
  // to column scaling: Jacobi scaling would only cost two more passes over
  // the Jacobian per iteration.
  solver_options.jacobi_scaling = false;
  // The lower bounds on d_q make Ceres run a projected Armijo line search
  // along every LM step. Its default cubic interpolation evaluates the
  // gradient at the trial point, i.e. every block's Jacobian once more;
  // quadratic interpolation needs only the cost there. Steps accepted at
  // full length, the usual case, are the same either way.
  solver_options.line_search_interpolation_type = ceres::QUADRATIC;
  if (!options.line_search) {
    solver_options.max_num_line_search_step_size_iterations = 0;
  }
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  // Points are eliminated first (group 0), frames form the Schur complement.
  // Ceres edits the ordering it is given, so it is rebuilt per solve.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t q = 0; q < data_.inv_dist.size(); ++q) {
    if (point_in_problem_[q])
      ordering->AddElementToGroup(&data_.inv_dist[q], 0);
  }
  for (size_t i = 0; i < data_.frames.size(); ++i) {
    if (frame_in_problem_[i]) {
      ordering->AddElementToGroup(data_.frames[i].data(), 1);
    }
  }
  solver_options.linear_solver_ordering = ordering;

  const double initial_penalty =
      TotalPenaltyCost(data_.penalties, data_.frames);

  PhotometricSolveSummary summary;
  SolveMonitor monitor(*this, options.max_successful_iterations, on_iteration,
                       &summary);
  solver_options.callbacks.push_back(&monitor);
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, problem_.get(), &ceres_summary);

  summary.num_iterations =
      std::max<int>(0, static_cast<int>(ceres_summary.iterations.size()) - 1);
  summary.evaluation_seconds =
      ceres_summary.residual_evaluation_time_in_seconds +
      ceres_summary.jacobian_evaluation_time_in_seconds;
  summary.jacobian_evaluation_seconds =
      ceres_summary.jacobian_evaluation_time_in_seconds;
  summary.num_residual_evaluations = ceres_summary.num_residual_evaluations;
  summary.num_jacobian_evaluations = ceres_summary.num_jacobian_evaluations;
  summary.linear_solver_seconds = ceres_summary.linear_solver_time_in_seconds;
  summary.preprocessor_seconds = ceres_summary.preprocessor_time_in_seconds;
  summary.total_seconds = ceres_summary.total_time_in_seconds;
  summary.termination_type = ceres_summary.termination_type;
  summary.message = ceres_summary.message;

  // The costs of the initial state and of the state kept (the last accepted
  // one; Ceres' final_cost can be a rejected candidate's), from the records.
  const bool need_final_pass =
      options.count_invalid_pixels || !summary.IsSolutionUsable();
  const PhotometricCost final_cost =
      need_final_pass ? EvaluateCost(options.linear_system.num_threads)
                      : PhotometricCost();
  const double final_penalty = TotalPenaltyCost(data_.penalties, data_.frames);
  summary.initial_penalty_cost = initial_penalty;
  summary.final_penalty_cost = final_penalty;
  if (summary.iterations.empty()) {
    // Ceres stopped before its first iteration: the state is the start.
    summary.initial_photometric_cost = final_cost.photometric;
  } else {
    summary.initial_photometric_cost =
        summary.iterations.front().cost - initial_penalty;
  }
  summary.final_photometric_cost =
      summary.IsSolutionUsable() && !summary.iterations.empty()
          ? summary.iterations.back().cost - final_penalty
          : final_cost.photometric;
  summary.num_out_of_image = final_cost.num_out_of_image;
  summary.num_behind_camera = final_cost.num_behind_camera;
  return summary;
}

PhotometricCost PhotometricProblem::EvaluateCost(int num_threads) const {
  const PhotometricCostSummary photometric = EvaluatePhotometricCost(
      data_.camera, images_, data_.frames, data_.patches, data_.inv_dist,
      data_.observations, options_, num_threads);
  PhotometricCost cost;
  cost.photometric = photometric.cost;
  cost.num_valid = photometric.num_valid;
  cost.num_out_of_image = photometric.num_out_of_image;
  cost.num_behind_camera = photometric.num_behind_camera;
  cost.penalty = TotalPenaltyCost(data_.penalties, data_.frames);
  return cost;
}

double PhotometricProblem::EvaluateCeresCost(int num_threads) {
  if (!problem_) {
    throw std::logic_error("EvaluateCeresCost: the problem is not Ceres'");
  }
  ceres::Problem::EvaluateOptions evaluate_options;
  evaluate_options.num_threads = num_threads;
  double cost = 0.0;
  problem_->Evaluate(evaluate_options, &cost, nullptr, nullptr, nullptr);
  return cost;
}

double PhotometricProblem::structure_seconds() const {
  return native_ ? native_->structure_seconds() : 0.0;
}

void PhotometricProblem::SetState(const std::vector<FrameParameters>& frames,
                                  const std::vector<double>& inv_dist) {
  if (frames.size() != data_.frames.size() ||
      inv_dist.size() != data_.inv_dist.size()) {
    Invalid("SetState: size mismatch");
  }
  // Checked before anything changes: a rejected state leaves the old one.
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!IsFinite(frames[i])) {
      Invalid("SetState: frame " + std::to_string(i) + " is not finite");
    }
  }
  std::vector<double> checked(inv_dist.size());
  for (size_t q = 0; q < inv_dist.size(); ++q) {
    checked[q] =
        CheckedInvDist(q, inv_dist[q], min_inv_dist_, &num_inv_dist_raised_);
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    data_.frames[i] = frames[i];
    NormaliseQuaternion(&data_.frames[i]);
  }
  std::copy(checked.begin(), checked.end(), data_.inv_dist.begin());
}

void PhotometricProblem::RestoreState(
    const std::vector<FrameParameters>& frames,
    const std::vector<double>& inv_dist) {
  if (frames.size() != data_.frames.size() ||
      inv_dist.size() != data_.inv_dist.size()) {
    Invalid("RestoreState: size mismatch");
  }
  for (const FrameParameters& frame : frames) {
    if (!IsFinite(frame)) Invalid("RestoreState: a frame is not finite");
  }
  for (double d : inv_dist) {
    if (!(std::isfinite(d) && d >= min_inv_dist_)) {
      Invalid("RestoreState: inverse distance " + std::to_string(d) +
              " below min_inv_dist or not finite");
    }
  }
  data_.frames = frames;
  data_.inv_dist = inv_dist;
}

void PhotometricProblem::SetPenalty(size_t k, const FrameParameters& global,
                                    const PenaltyWeights& rho) {
  if (k >= data_.penalties.size() || !ValidWeights(rho) || !IsFinite(global)) {
    Invalid(
        "SetPenalty: index out of range, a weight < 0 or a global that "
        "is not finite");
  }
  data_.penalties[k].global = global;
  NormaliseQuaternion(&data_.penalties[k].global);
  data_.penalties[k].rho = rho;
}

void PhotometricProblem::SetPenaltyWeights(const PenaltyWeights& rho) {
  if (!ValidWeights(rho)) Invalid("SetPenaltyWeights: a weight < 0");
  for (FramePenalty& penalty : data_.penalties) penalty.rho = rho;
}

}  // namespace dpba
