// Time and memory of the central pba problem (eq. 1) per LM iteration and
// observation: builds the problem of a generated (or read) map and runs a
// fixed number of LM iterations with the analytic Jacobians, first on the
// native solver (1 thread, then --threads, then 1 thread factoring with
// CHOLMOD instead of Eigen), then on the Ceres path (1 thread), then the Ceres
// path with a trivial reference residual (Ceres' own share of an iteration,
// measured in the same run as the figures to compare it with), then a subset of
// the map with analytic and autodiff Jacobians on the Ceres path for their
// ratio, and times the analytic cost functions alone over the whole map (the
// residual's share of an iteration). Each solver's peak RSS counts from the
// same base (map and images loaded). Writes one JSON object to stdout.
//
// Usage: dpba_bench_pba [--preset tiny|small|euroc] [--seed S] [--map DIR]
//                       [--iterations N] [--autodiff_observations M]
//                       [--threads T]
//                       [--linear_solver sparse_schur|iterative_schur]
//                       [--sparse_library eigen|suite_sparse]
// Exit codes: 0 success, 1 an unreadable map or a failed LM run, 2 bad
// command line.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <ceres/sized_cost_function.h>
#include <malloc.h>
#include <spdlog/spdlog.h>

#include "bench/cost_function_pass.h"
#include "common/geometry/image.h"
#include "common/map/map.h"
#include "common/map/map_io.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "common/stages/pba.h"
#include "common/synth/scene_generator.h"
#include "common/util/cli.h"
#include "common/util/memory.h"
#include "common/util/timer.h"

namespace dpba {
namespace {

struct BenchOptions {
  std::string preset = "small";
  int64_t seed = 1;
  std::string map_directory;  // read instead of generating when set
  int iterations = 5;
  int64_t autodiff_observations = 300000;
  int threads = 2;  // the native solver's second run
  LinearSolver linear_solver = LinearSolver::kSparseSchur;
  SparseLibrary sparse_library = SparseLibrary::kEigen;
  ImageInterpolation interpolation = ImageInterpolation::kDso;
};

// The photometric options of the bench's runs: the defaults with
// `jacobians` and the chosen interpolation.
PhotometricOptions BenchPhotometricOptions(const BenchOptions& options,
                                           PhotometricJacobians jacobians) {
  PhotometricOptions photometric;
  photometric.jacobians = jacobians;
  photometric.interpolation = options.interpolation;
  return photometric;
}

// Ceres' Jacobian values of one photometric block: 8 rows over the tangent
// sizes 8 + 8 + 1.
constexpr int64_t kJacobianBytesPerObservation =
    kPatternSize * (2 * kFrameTangentSize + 1) * sizeof(double);

// Heap bytes in use (glibc).
int64_t HeapBytesInUse() { return static_cast<int64_t>(mallinfo2().uordblks); }

// Lets the next VmHWM reading start from the current RSS (Linux >= 4.0).
void ResetPeakRss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// Frames [0, num_frames) with the points hosted there and their
// observations inside the range.
PhotometricProblemData Prefix(const PhotometricProblemData& all,
                              int64_t num_frames) {
  PhotometricProblemData prefix;
  prefix.camera = all.camera;
  prefix.frames.assign(all.frames.begin(), all.frames.begin() + num_frames);
  std::vector<int64_t> local_point(all.inv_dist.size(), -1);
  for (const PhotometricObservation& obs : all.observations) {
    if (obs.host >= num_frames || obs.target >= num_frames) continue;
    if (local_point[obs.point] < 0) {
      local_point[obs.point] = static_cast<int64_t>(prefix.inv_dist.size());
      prefix.point_hosts.push_back(obs.host);
      prefix.patches.push_back(all.patches[obs.point]);
      prefix.inv_dist.push_back(all.inv_dist[obs.point]);
    }
    PhotometricObservation local = obs;
    local.point = local_point[obs.point];
    prefix.observations.push_back(local);
  }
  return prefix;
}

// The analytic cost functions alone, called directly over all blocks of
// `data` in its order: time per observation of one residual-only and of one
// Jacobian evaluation. With the LM figures this splits an iteration into the
// residual's own work and Ceres' work around it.
struct CostFunctionFigures {
  double residual_us = 0.0;
  double jacobian_us = 0.0;
};

CostFunctionFigures TimeCostFunctions(const PhotometricProblemData& data,
                                      const std::vector<const Image*>& images,
                                      const PhotometricOptions& photometric) {
  std::vector<PhotometricTarget> targets;
  targets.reserve(images.size());
  for (const Image* image : images) {
    targets.emplace_back(&data.camera, image, photometric);
  }
  std::deque<PhotometricCostFunction> costs;
  std::vector<const ceres::CostFunction*> blocks;
  for (const PhotometricObservation& obs : data.observations) {
    blocks.push_back(&costs.emplace_back(&data.patches[obs.point],
                                         &targets[obs.target], obs.weight));
  }
  std::vector<size_t> map_order(blocks.size());
  std::iota(map_order.begin(), map_order.end(), size_t{0});
  double checksum = 0.0;
  auto pass_us = [&](bool with_jacobians) {
    return TimeEvaluatePass(blocks, data.observations, data.frames,
                            data.inv_dist, map_order, with_jacobians,
                            &checksum) *
           1e6 / static_cast<double>(blocks.size());
  };
  CostFunctionFigures figures;
  figures.residual_us = pass_us(false);
  figures.jacobian_us = pass_us(true);
  // Keeps the evaluations from being optimised away.
  if (!std::isfinite(checksum)) std::cerr << "non-finite evaluations\n";
  return figures;
}

struct LmFigures {
  int64_t observations = 0;
  int iterations = 0;
  int threads = 1;
  double build_seconds = 0.0;
  // The native solver's structure, once per problem (in build_seconds).
  double structure_seconds = 0.0;
  // A second Solve of the same problem, as a local update's next outer
  // iteration: what it spends before its first evaluation (Ceres: its
  // preprocessing, again; the native solver: nothing, its structure is the
  // problem's).
  double second_solve_preprocess_seconds = 0.0;
  // Heap allocated by building the problem: Ceres' parameter and residual
  // blocks, the cost functions and the targets (the data is moved in).
  int64_t build_heap_bytes = 0;
  double preprocess_seconds = 0.0;  // Ceres' preprocessing, once per Solve
  // Iteration 0's evaluation at the initial point, once per Solve.
  double initial_evaluation_us = 0.0;  // per observation
  // Per observation and LM iteration, iterations 1..N.
  double us_per_observation_iteration = 0.0;
  double cpu_us_per_observation_iteration = 0.0;  // the same in CPU time
  double evaluation_us = 0.0;
  double linear_solver_us = 0.0;
  // The native solver's split of an iteration: Jacobian evaluation with the
  // accumulation of the normal equations, the points' elimination, the
  // reduced camera system's factorisation and solve, back-substitution,
  // the cost-only evaluation of the step.
  double linearize_us = 0.0;
  double schur_us = 0.0;
  double factorization_us = 0.0;
  double back_substitution_us = 0.0;
  double step_evaluation_us = 0.0;
  // Peak RSS over the bench's base while this solver ran, per observation.
  double peak_rss_over_base_per_observation = 0.0;
  // Per observation and evaluation, and evaluations per iteration.
  double residual_evaluation_us = 0.0;
  double jacobian_evaluation_us = 0.0;
  double residual_evaluations_per_iteration = 0.0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

// The reference for Ceres' own share of an LM iteration: a residual that
// costs next to nothing, over the blocks of a photometric one. It is linear
// in t, a, b of both frames and in d_q, with coefficients from a small
// table, and its rotation columns are zero. Its LM model is exact (rho = 1),
// so from a small trust region every step is accepted and each iteration
// does the evaluations and the Schur solve of a photometric one.
class ReferenceCostFunction final
    : public ceres::SizedCostFunction<kPatternSize, kFrameAmbientSize,
                                      kFrameAmbientSize, 1> {
 public:
  // Per residual: constant, host (t, a, b), target (t, a, b), d_q.
  static constexpr int kPerResidual = 12;
  using Coefficients = std::array<double, kPatternSize * kPerResidual>;

  explicit ReferenceCostFunction(const Coefficients* coefficients)
      : coefficients_(coefficients) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    constexpr int kTranslation = 4;  // ambient index of t, then a, b
    for (int k = 0; k < kPatternSize; ++k) {
      const double* c = coefficients_->data() + k * kPerResidual;
      double r = c[0] + c[11] * parameters[2][0];
      for (int m = 0; m < 5; ++m) {
        r += c[1 + m] * parameters[0][kTranslation + m] +
             c[6 + m] * parameters[1][kTranslation + m];
      }
      residuals[k] = r;
      if (jacobians == nullptr) continue;
      for (int frame = 0; frame < 2; ++frame) {
        if (jacobians[frame] == nullptr) continue;
        // Tangent columns (δω, δt, δa, δb) and the zero ninth column.
        double* row = jacobians[frame] + k * kFrameAmbientSize;
        std::fill(row, row + kFrameAmbientSize, 0.0);
        std::copy(c + 1 + 5 * frame, c + 6 + 5 * frame, row + 3);
      }
      if (jacobians[2] != nullptr) jacobians[2][k] = c[11];
    }
    return true;
  }

 private:
  const Coefficients* coefficients_;
};

// 1/λ of the reference solve: small enough that its 5-10 steps stay far
// from the optimum of the linear problem.
constexpr double kReferenceTrustRegionRadius = 1e-6;

// Which solver a run uses, on how many threads, with which factorisation.
struct SolverChoice {
  PhotometricSolver solver = PhotometricSolver::kNative;
  int threads = 1;
  SparseLibrary library = SparseLibrary::kEigen;
};

// make_cost: the reference residual in place of the photometric one (Ceres
// path). base_rss: the RSS the peak is taken over (the peak is reset here).
LmFigures RunLm(PhotometricProblemData data,
                const std::vector<const Image*>& images,
                PhotometricJacobians jacobians, const SolverChoice& choice,
                const BenchOptions& options, int64_t base_rss,
                const PhotometricCostFactory& make_cost = {}) {
  malloc_trim(0);
  ResetPeakRss();
  const PhotometricOptions photometric =
      BenchPhotometricOptions(options, jacobians);
  LmFigures figures;
  figures.observations = static_cast<int64_t>(data.observations.size());
  figures.threads = choice.threads;
  const auto start = std::chrono::steady_clock::now();
  const int64_t heap_before = HeapBytesInUse();
  PhotometricProblem problem(std::move(data), images, photometric,
                             PbaOptions().lm.min_inv_dist, choice.solver,
                             make_cost);
  figures.build_heap_bytes = HeapBytesInUse() - heap_before;
  figures.build_seconds = SecondsSince(start);
  figures.structure_seconds = problem.structure_seconds();
  PhotometricSolveOptions solve;
  solve.linear_system.num_threads = choice.threads;
  solve.max_iterations = options.iterations;
  solve.function_tolerance = 0.0;
  solve.gradient_tolerance = 0.0;
  solve.parameter_tolerance = 0.0;
  solve.linear_system.linear_solver = options.linear_solver;
  solve.linear_system.sparse_library = choice.library;
  solve.count_invalid_pixels = false;
  if (make_cost)
    solve.initial_trust_region_radius = kReferenceTrustRegionRadius;
  // CPU time at iteration 0 and at the last iteration.
  double cpu_seconds_first = 0.0;
  double cpu_seconds_last = 0.0;
  const PhotometricSolveSummary summary = problem.Solve(
      solve,
      [&](const PhotometricIterationRecord& record, const PhotometricProblem&) {
        cpu_seconds_last = ProcessCpuSeconds();
        if (record.iteration == 0) cpu_seconds_first = cpu_seconds_last;
      });
  if (!summary.IsSolutionUsable() || summary.num_iterations == 0) {
    throw std::runtime_error("LM failed: " + summary.message);
  }
  figures.iterations = summary.num_iterations;
  {
    PhotometricSolveOptions again = solve;
    again.max_iterations = 1;
    const PhotometricSolveSummary second = problem.Solve(again);
    figures.second_solve_preprocess_seconds = second.preprocessor_seconds;
  }
  // The iteration times count from the start of Ceres' preprocessing;
  // iteration 0 adds the evaluation at the initial point. Both run once
  // per Solve and are left out of the per-iteration time.
  figures.preprocess_seconds = summary.preprocessor_seconds;
  const double initial_seconds =
      summary.iterations.front().time_seconds - summary.preprocessor_seconds;
  const double iterations_seconds = summary.iterations.back().time_seconds -
                                    summary.iterations.front().time_seconds;
  const auto n = static_cast<double>(figures.observations);
  const double per = 1e6 / (n * figures.iterations);
  figures.initial_evaluation_us = initial_seconds * 1e6 / n;
  figures.us_per_observation_iteration = iterations_seconds * per;
  figures.cpu_us_per_observation_iteration =
      (cpu_seconds_last - cpu_seconds_first) * per;
  // The initial point's evaluation is one of each kind.
  const double residual_seconds =
      summary.evaluation_seconds - summary.jacobian_evaluation_seconds;
  figures.residual_evaluation_us =
      residual_seconds * 1e6 / (n * summary.num_residual_evaluations);
  figures.jacobian_evaluation_us = summary.jacobian_evaluation_seconds * 1e6 /
                                   (n * summary.num_jacobian_evaluations);
  figures.residual_evaluations_per_iteration =
      static_cast<double>(summary.num_residual_evaluations - 1) /
      figures.iterations;
  figures.evaluation_us = (summary.evaluation_seconds - initial_seconds) * per;
  figures.linear_solver_us = summary.linear_solver_seconds * per;
  // Iteration 0 evaluates with Jacobians only (the native solver: one
  // linearisation); the residual-only evaluations are the steps'.
  figures.step_evaluation_us = residual_seconds * per;
  figures.linearize_us = figures.evaluation_us - figures.step_evaluation_us;
  figures.schur_us = summary.schur_seconds * per;
  figures.factorization_us = summary.factorization_seconds * per;
  figures.back_substitution_us = summary.back_substitution_seconds * per;
  figures.peak_rss_over_base_per_observation =
      static_cast<double>(PeakRssBytes() - base_rss) / n;
  figures.initial_cost = summary.initial_photometric_cost;
  figures.final_cost = summary.final_photometric_cost;
  std::fprintf(stderr,
               "dpba_bench_pba: %s solver, %d thread(s), %s: %d iterations "
               "of %lld observations in %.1f s\n",
               ToString(choice.solver).c_str(), choice.threads,
               ToString(choice.library).c_str(), figures.iterations,
               static_cast<long long>(figures.observations),
               SecondsSince(start));
  return figures;
}

void PrintLm(const char* name, const LmFigures& f, bool last) {
  std::printf(
      "  \"%s\": {\"observations\": %lld, \"iterations\": %d, "
      "\"threads\": %d, \"build_seconds\": %.2f, "
      "\"structure_seconds\": %.2f, \"preprocess_seconds\": %.2f, "
      "\"initial_evaluation_us\": %.3f, "
      "\"us_per_observation_iteration\": %.3f, "
      "\"cpu_us_per_observation_iteration\": %.3f, \"evaluation_us\": %.3f, "
      "\"linear_solver_us\": %.3f, \"residual_evaluation_us\": %.3f, "
      "\"jacobian_evaluation_us\": %.3f, "
      "\"residual_evaluations_per_iteration\": %.2f, "
      "\"linearize_us\": %.3f, \"schur_us\": %.3f, "
      "\"factorization_us\": %.3f, \"back_substitution_us\": %.3f, "
      "\"step_evaluation_us\": %.3f, "
      "\"peak_rss_over_base_per_observation\": %.0f, "
      "\"second_solve_preprocess_seconds\": %.2f, "
      "\"initial_cost\": %.6e, \"final_cost\": %.6e}%s\n",
      name, static_cast<long long>(f.observations), f.iterations, f.threads,
      f.build_seconds, f.structure_seconds, f.preprocess_seconds,
      f.initial_evaluation_us, f.us_per_observation_iteration,
      f.cpu_us_per_observation_iteration, f.evaluation_us, f.linear_solver_us,
      f.residual_evaluation_us, f.jacobian_evaluation_us,
      f.residual_evaluations_per_iteration, f.linearize_us, f.schur_us,
      f.factorization_us, f.back_substitution_us, f.step_evaluation_us,
      f.peak_rss_over_base_per_observation, f.second_solve_preprocess_seconds,
      f.initial_cost, f.final_cost, last ? "" : ",");
}

int Run(const BenchOptions& options) {
  spdlog::set_level(spdlog::level::warn);
  const auto start = std::chrono::steady_clock::now();
  Map map;
  std::vector<Image> images;
  std::string source;
  if (!options.map_directory.empty()) {
    MapReadOptions read_options;
    read_options.check_images = false;
    map = ReadMap(options.map_directory, read_options);
    for (const Frame& frame : map.frames) {
      images.push_back(LoadImage(
          (std::filesystem::path(map.directory) / frame.image).string()));
    }
    source = options.map_directory;
  } else {
    synth::SceneGeneratorOptions generator =
        synth::PresetOptions(options.preset);
    generator.seed = options.seed;
    synth::SyntheticMap synthetic = synth::GenerateSyntheticMap(generator);
    for (const cv::Mat& mat : synthetic.images) images.emplace_back(mat);
    map = std::move(synthetic.map);
    source =
        "preset " + options.preset + " seed " + std::to_string(options.seed);
  }
  map.RebuildIndex();
  const double setup_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  int64_t image_bytes = 0;
  std::vector<const Image*> image_pointers;
  for (const Image& image : images) {
    image_bytes += static_cast<int64_t>(image.NumBytes());
    image_pointers.push_back(&image);
  }

  // Memory of the central problem from here on: map, images and problem.
  malloc_trim(0);
  const int64_t base_rss = CurrentRssBytes();
  PhotometricProblemData data = MakeCentralProblemData(map, images);
  const auto num_observations = static_cast<int64_t>(data.observations.size());
  const int64_t data_bytes = static_cast<int64_t>(
      data.patches.size() *
          (sizeof(HostPatch) + sizeof(double) + sizeof(int64_t)) +
      data.observations.size() * sizeof(PhotometricObservation) +
      data.frames.size() * sizeof(FrameParameters));
  const SolverChoice ceres{PhotometricSolver::kCeres, 1,
                           options.sparse_library};
  const LmFigures native =
      RunLm(std::move(data), image_pointers, PhotometricJacobians::kAnalytic,
            {PhotometricSolver::kNative, 1, SparseLibrary::kEigen}, options,
            base_rss);
  const LmFigures native_threads = RunLm(
      MakeCentralProblemData(map, images), image_pointers,
      PhotometricJacobians::kAnalytic,
      {PhotometricSolver::kNative, options.threads, SparseLibrary::kEigen},
      options, base_rss);
  const LmFigures native_suite_sparse =
      RunLm(MakeCentralProblemData(map, images), image_pointers,
            PhotometricJacobians::kAnalytic,
            {PhotometricSolver::kNative, 1, SparseLibrary::kSuiteSparse},
            options, base_rss);
  const LmFigures full =
      RunLm(MakeCentralProblemData(map, images), image_pointers,
            PhotometricJacobians::kAnalytic, ceres, options, base_rss);
  data = MakeCentralProblemData(map, images);
  std::vector<ReferenceCostFunction::Coefficients> reference_table(256);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> coefficient(-1.0, 1.0);
  for (auto& coefficients : reference_table) {
    for (double& c : coefficients) c = coefficient(rng);
  }
  const LmFigures reference = RunLm(
      data, image_pointers, PhotometricJacobians::kAnalytic, ceres, options,
      base_rss, [&reference_table](const PhotometricObservation& observation) {
        const auto entry =
            static_cast<size_t>(observation.point * 31 + observation.target) %
            reference_table.size();
        return std::make_unique<ReferenceCostFunction>(&reference_table[entry]);
      });

  // A prefix of the map's frames with about autodiff_observations.
  int64_t num_frames = static_cast<int64_t>(data.frames.size());
  while (num_frames > 2 &&
         static_cast<int64_t>(Prefix(data, num_frames).observations.size()) >
             options.autodiff_observations) {
    num_frames = std::max<int64_t>(2, num_frames * 3 / 4);
  }
  const PhotometricProblemData subset = Prefix(data, num_frames);
  const std::vector<const Image*> subset_images(
      image_pointers.begin(), image_pointers.begin() + num_frames);
  const LmFigures subset_analytic =
      RunLm(subset, subset_images, PhotometricJacobians::kAnalytic, ceres,
            options, base_rss);
  const LmFigures subset_autodiff =
      RunLm(subset, subset_images, PhotometricJacobians::kAutodiff, ceres,
            options, base_rss);
  const CostFunctionFigures cost_functions = TimeCostFunctions(
      data, image_pointers,
      BenchPhotometricOptions(options, PhotometricJacobians::kAnalytic));
  // The cost functions' share of an LM iteration, at the evaluation counts
  // of the full run.
  const double cost_function_us =
      cost_functions.jacobian_us +
      full.residual_evaluations_per_iteration * cost_functions.residual_us;

  const double n = static_cast<double>(num_observations);
  std::printf("{\n  \"source\": \"%s\",\n", source.c_str());
  std::printf("  \"camera\": \"%s %dx%d\",\n",
              ToString(map.camera.model()).c_str(), map.camera.width(),
              map.camera.height());
  std::printf(
      "  \"frames\": %zu,\n  \"points\": %zu,\n  \"observations\": "
      "%lld,\n",
      map.frames.size(), map.points.size(),
      static_cast<long long>(num_observations));
  std::printf(
      "  \"setup_seconds\": %.1f,\n"
      "  \"linear_solver\": \"%s\",\n  \"sparse_library\": \"%s\",\n"
      "  \"interpolation\": \"%s\",\n",
      setup_seconds, ToString(options.linear_solver).c_str(),
      ToString(options.sparse_library).c_str(),
      ToString(options.interpolation).c_str());
  PrintLm("native", native, false);
  PrintLm("native_threads", native_threads, false);
  PrintLm("native_suite_sparse", native_suite_sparse, false);
  PrintLm("analytic", full, false);
  PrintLm("ceres_reference", reference, false);
  // Same-run ratios: the native solver against the Ceres path and Ceres'
  // floor, its structure against one of its iterations, its speed-up on
  // --threads threads.
  const double native_iteration_seconds =
      native.us_per_observation_iteration * n * 1e-6;
  std::printf(
      "  \"native_over_ceres\": %.3f,\n  \"native_over_reference\": %.3f,\n"
      "  \"native_structure_over_iteration\": %.3f,\n"
      "  \"native_threads_speedup\": %.3f,\n"
      "  \"native_factorization_eigen_over_suite_sparse\": %.3f,\n"
      "  \"analytic_over_reference\": %.3f,\n",
      native.us_per_observation_iteration / full.us_per_observation_iteration,
      native.us_per_observation_iteration /
          reference.us_per_observation_iteration,
      native.structure_seconds / native_iteration_seconds,
      native.us_per_observation_iteration /
          native_threads.us_per_observation_iteration,
      native.factorization_us / native_suite_sparse.factorization_us,
      full.us_per_observation_iteration /
          reference.us_per_observation_iteration);
  PrintLm("subset_analytic", subset_analytic, false);
  PrintLm("subset_autodiff", subset_autodiff, false);
  std::printf(
      "  \"cost_function_alone\": {\"residual_evaluation_us\": %.3f, "
      "\"jacobian_evaluation_us\": %.3f, \"us_per_observation_iteration\": "
      "%.3f, \"rest_of_iteration_us\": %.3f},\n",
      cost_functions.residual_us, cost_functions.jacobian_us, cost_function_us,
      full.us_per_observation_iteration - cost_function_us);
  std::printf("  \"autodiff_over_analytic\": %.2f,\n",
              subset_autodiff.us_per_observation_iteration /
                  subset_analytic.us_per_observation_iteration);
  // Whole-process peak RSS per observation of each solver's run: the base
  // (map, images) plus the run's peak over it.
  const double base_per_observation = static_cast<double>(base_rss) / n;
  std::printf(
      "  \"memory\": {\"base_rss_bytes\": %lld, "
      "\"native_peak_rss_per_observation\": %.0f, "
      "\"peak_rss_per_observation\": %.0f, "
      "\"native_problem_peak_per_observation\": %.0f, "
      "\"problem_peak_per_observation\": %.0f,\n"
      "    \"estimate_per_observation\": {\"images\": %.0f, "
      "\"problem_data\": %.0f, \"native_build_heap\": %.0f, "
      "\"problem_blocks_heap\": %.0f, \"jacobian\": %.0f}}\n}\n",
      static_cast<long long>(base_rss),
      base_per_observation + native.peak_rss_over_base_per_observation,
      base_per_observation + full.peak_rss_over_base_per_observation,
      native.peak_rss_over_base_per_observation,
      full.peak_rss_over_base_per_observation, image_bytes / n, data_bytes / n,
      native.build_heap_bytes / n, full.build_heap_bytes / n,
      kJacobianBytesPerObservation * 1.0);
  return 0;
}

int Main(int argc, char** argv) {
  BenchOptions options;
  CLI::App app(
      "Time and memory per LM iteration and observation of the central pba "
      "problem of a generated or read map; writes one JSON object to stdout.",
      "dpba_bench_pba");
  app.add_option("--preset", options.preset, "synthetic map to generate")
      ->capture_default_str()
      ->check(CLI::IsMember(synth::PresetNames()));
  app.add_option("--seed", options.seed, "seed of the generated map, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--map", options.map_directory,
                 "map directory to read instead of generating one");
  app.add_option("--iterations", options.iterations,
                 "LM iterations per solve, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--autodiff_observations", options.autodiff_observations,
                 "about this many observations in the analytic vs autodiff "
                 "subset, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--threads", options.threads,
                 "threads of the native solver's second run, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  AddEnumOption(&app, "--linear_solver", &options.linear_solver,
                "Ceres linear solver");
  AddEnumOption(&app, "--sparse_library", &options.sparse_library,
                "sparse linear algebra library");
  AddEnumOption(&app, "--interpolation", &options.interpolation,
                "how the target images are read (photometric.interpolation)");
  if (const auto exit_code = ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }
  return RunProgram("dpba_bench_pba", [&] { return Run(options); });
}

}  // namespace
}  // namespace dpba

int main(int argc, char** argv) { return dpba::Main(argc, argv); }
