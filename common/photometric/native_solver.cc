#include "common/photometric/native_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <thread>
#include <utility>

#include "common/util/options.h"
#include "common/util/timer.h"

namespace dpba {
namespace {

constexpr int kTangent = kFrameTangentSize;
using RowJacobian =
    Eigen::Matrix<double, kPatternSize, kFrameAmbientSize, Eigen::RowMajor>;
using PenaltyJacobian = Eigen::Matrix<double, kPenaltyResiduals,
                                      kFrameAmbientSize, Eigen::RowMajor>;
using Vec8 = Eigen::Matrix<double, kTangent, 1>;
using PatternVector = Eigen::Matrix<double, kPatternSize, 1>;

// Contiguous chunks of [0, n) for num_threads threads: at least one, and
// none empty unless n is 0.
size_t NumChunks(size_t n, int num_threads) {
  return std::max<size_t>(1, std::min(n, static_cast<size_t>(num_threads)));
}

// Runs body(chunk, begin, end) for the num_chunks contiguous chunks of
// [0, n), chunk 0 on the calling thread.
template <class Body>
void ForEachChunk(size_t n, size_t num_chunks, const Body& body) {
  auto run = [&](size_t chunk) {
    body(chunk, n * chunk / num_chunks, n * (chunk + 1) / num_chunks);
  };
  std::vector<std::thread> workers;
  for (size_t chunk = 1; chunk < num_chunks; ++chunk) {
    workers.emplace_back(run, chunk);
  }
  run(0);
  for (std::thread& worker : workers) worker.join();
}

}  // namespace

bool NativeLmOptions::Check(std::string* why) const {
  return CheckField(min_lm_diagonal > 0.0, "min_lm_diagonal", "> 0",
                    min_lm_diagonal, why) &&
         CheckFields(max_lm_diagonal >= min_lm_diagonal,
                     {{"min_lm_diagonal", min_lm_diagonal},
                      {"max_lm_diagonal", max_lm_diagonal}},
                     "min_lm_diagonal <= max_lm_diagonal", why) &&
         CheckField(min_relative_decrease > 0.0, "min_relative_decrease", "> 0",
                    min_relative_decrease, why) &&
         CheckField(max_trust_region_radius > 0.0, "max_trust_region_radius",
                    "> 0", max_trust_region_radius, why) &&
         CheckField(min_trust_region_radius > 0.0, "min_trust_region_radius",
                    "> 0", min_trust_region_radius, why) &&
         CheckField(max_num_consecutive_invalid_steps >= 1,
                    "max_num_consecutive_invalid_steps", ">= 1",
                    max_num_consecutive_invalid_steps, why);
}

void ReducedCameraFactorization::AnalyzePattern(
    const Eigen::SparseMatrix<double>& S) {
  ldlt_.analyzePattern(S);
}

bool ReducedCameraFactorization::Factorize(
    const Eigen::SparseMatrix<double>& S) {
  ldlt_.factorize(S);
  return ldlt_.info() == Eigen::Success;
}

Eigen::VectorXd ReducedCameraFactorization::Solve(
    const Eigen::VectorXd& rhs) const {
  return ldlt_.solve(rhs);
}

NativeSolver::NativeSolver(PhotometricProblemData data,
                           std::vector<const Image*> images,
                           const PhotometricOptions& options,
                           double min_inv_dist,
                           const NativeLmOptions& lm_options)
    : data_(std::move(data)),
      images_(std::move(images)),
      options_(options),
      min_inv_dist_(min_inv_dist),
      lm_options_(lm_options) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!options_.Check(&why)) {
    throw std::invalid_argument("NativeSolver: PhotometricOptions: " + why);
  }
  if (!lm_options_.Check(&why)) {
    throw std::invalid_argument("NativeSolver: NativeLmOptions: " + why);
  }
  PreparePhotometricProblemData(&data_, images_, min_inv_dist_);
  targets_.reserve(images_.size());
  for (const Image* image : images_) {
    targets_.emplace_back(&data_.camera, image, options_);
  }
  for (const FramePenalty& penalty : data_.penalties) {
    penalty_costs_.emplace_back(CreateFramePenaltyCostFunction(
        &penalty, PhotometricJacobians::kAnalytic));
  }

  // Variable frames: in some term and not constant, as in Ceres' reduced
  // program.
  const size_t num_frames = data_.frames.size();
  std::vector<bool> in_term(num_frames, false);
  for (const PhotometricObservation& obs : data_.observations) {
    in_term[obs.host] = in_term[obs.target] = true;
  }
  for (const FramePenalty& penalty : data_.penalties) {
    in_term[penalty.frame] = true;
  }
  for (int64_t frame : data_.constant_frames) in_term[frame] = false;
  frame_block_.assign(num_frames, -1);
  for (size_t i = 0; i < num_frames; ++i) {
    if (!in_term[i]) continue;
    frame_block_[i] = static_cast<int64_t>(block_frames_.size());
    block_frames_.push_back(static_cast<int64_t>(i));
  }

  // Points grouped by host (stable in point index), their observations.
  const size_t num_all_points = data_.inv_dist.size();
  std::vector<std::vector<int64_t>> obs_of_point(num_all_points);
  for (size_t n = 0; n < data_.observations.size(); ++n) {
    obs_of_point[data_.observations[n].point].push_back(
        static_cast<int64_t>(n));
  }
  for (size_t q = 0; q < num_all_points; ++q) {
    if (!obs_of_point[q].empty()) points_.push_back(static_cast<int64_t>(q));
  }
  std::stable_sort(points_.begin(), points_.end(),
                   [this](int64_t p, int64_t q) {
                     return data_.point_hosts[p] < data_.point_hosts[q];
                   });
  const int64_t num_blocks = num_frame_blocks();
  std::vector<std::vector<int64_t>> rows_of_col(num_blocks);
  for (int64_t b = 0; b < num_blocks; ++b) rows_of_col[b].push_back(b);
  point_obs_begin_.push_back(0);
  point_block_begin_.push_back(0);
  for (int64_t q : points_) {
    const auto first_block = static_cast<int64_t>(point_blocks_.size());
    auto add_block = [&](int64_t frame) {
      const int64_t block = frame_block_[frame];
      if (block < 0) return;
      if (std::find(point_blocks_.begin() + first_block, point_blocks_.end(),
                    block) == point_blocks_.end()) {
        point_blocks_.push_back(block);
      }
    };
    add_block(data_.point_hosts[q]);
    for (int64_t n : obs_of_point[q]) {
      point_obs_.push_back(n);
      add_block(data_.observations[n].target);
    }
    point_obs_begin_.push_back(static_cast<int64_t>(point_obs_.size()));
    point_block_begin_.push_back(static_cast<int64_t>(point_blocks_.size()));
    slot_point_.resize(point_blocks_.size(),
                       static_cast<int64_t>(point_obs_begin_.size()) - 2);
    // Eliminating the point couples all its frames pairwise.
    for (auto a = point_blocks_.begin() + first_block; a != point_blocks_.end();
         ++a) {
      for (auto b = a + 1; b != point_blocks_.end(); ++b) {
        rows_of_col[std::min(*a, *b)].push_back(std::max(*a, *b));
      }
    }
  }
  // The slots of each block, in point order.
  block_slot_begin_.assign(num_blocks + 1, 0);
  for (int64_t block : point_blocks_) ++block_slot_begin_[block + 1];
  for (int64_t b = 0; b < num_blocks; ++b) {
    block_slot_begin_[b + 1] += block_slot_begin_[b];
  }
  block_slots_.resize(point_blocks_.size());
  std::vector<int64_t> next(block_slot_begin_.begin(),
                            block_slot_begin_.end() - 1);
  for (size_t slot = 0; slot < point_blocks_.size(); ++slot) {
    block_slots_[next[point_blocks_[slot]]++] = static_cast<int64_t>(slot);
  }
  pair_begin_.push_back(0);
  for (std::vector<int64_t>& rows : rows_of_col) {
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    pair_rows_.insert(pair_rows_.end(), rows.begin(), rows.end());
    pair_begin_.push_back(static_cast<int64_t>(pair_rows_.size()));
  }

  // S's pattern: per pair an 8x8 block (full on the diagonal), column-major
  // so that block column c's pairs are consecutive in every column.
  const int64_t size = kTangent * num_blocks;
  S_.resize(size, size);
  std::vector<Eigen::Triplet<double>> pattern;
  pattern.reserve(static_cast<size_t>(kTangent * kTangent) * pair_rows_.size());
  for (int64_t c = 0; c < num_blocks; ++c) {
    for (int64_t k = pair_begin_[c]; k < pair_begin_[c + 1]; ++k) {
      for (int col = 0; col < kTangent; ++col) {
        for (int row = 0; row < kTangent; ++row) {
          pattern.emplace_back(kTangent * pair_rows_[k] + row,
                               kTangent * c + col, 0.0);
        }
      }
    }
  }
  S_.setFromTriplets(pattern.begin(), pattern.end());
  S_.makeCompressed();
  factorization_.AnalyzePattern(S_);

  H_ff_.resize(pair_rows_.size());
  g_f_.resize(size);
  b_.resize(size);
  H_pp_.resize(points_.size());
  g_p_.resize(points_.size());
  H_pp_damped_.resize(points_.size());
  H_pf_.resize(kTangent * point_blocks_.size());
  structure_seconds_ = SecondsSince(start);
}

int64_t NativeSolver::PairIndex(int64_t row_block, int64_t col_block) const {
  const auto first = pair_rows_.begin() + pair_begin_[col_block];
  const auto last = pair_rows_.begin() + pair_begin_[col_block + 1];
  return std::lower_bound(first, last, row_block) - pair_rows_.begin();
}

double NativeSolver::AccumulatePoints(size_t begin, size_t end, Mat8* H_ff,
                                      Eigen::VectorXd* g_f) {
  double cost = 0.0;
  PatternVector f, J_inv_dist;
  RowJacobian J_host, J_target;
  for (size_t p = begin; p < end; ++p) {
    const int64_t q = points_[p];
    const int64_t host = data_.point_hosts[q];
    const int64_t host_block = frame_block_[host];
    const int64_t first_block = point_block_begin_[p];
    const int64_t num_point_blocks = point_block_begin_[p + 1] - first_block;
    auto slot_of = [&](int64_t block) {
      return std::find(point_blocks_.begin() + first_block,
                       point_blocks_.begin() + first_block + num_point_blocks,
                       block) -
             point_blocks_.begin();
    };
    double H_pp = 0.0;
    double g_p = 0.0;
    for (int64_t k = point_obs_begin_[p]; k < point_obs_begin_[p + 1]; ++k) {
      const PhotometricObservation& obs = data_.observations[point_obs_[k]];
      const PhotometricCostFunction cost_function(
          &data_.patches[q], &targets_[obs.target], obs.weight);
      const double* parameters[3] = {data_.frames[host].data(),
                                     data_.frames[obs.target].data(),
                                     &data_.inv_dist[q]};
      double* jacobians[3] = {J_host.data(), J_target.data(),
                              J_inv_dist.data()};
      cost_function.Evaluate(parameters, f.data(), jacobians);
      cost += f.squaredNorm();
      H_pp += J_inv_dist.squaredNorm();
      g_p += J_inv_dist.dot(f);
      // Frame columns: the first 8 of 9 (FrameManifold's tangent).
      const auto J_i = J_host.leftCols<kTangent>();
      const auto J_j = J_target.leftCols<kTangent>();
      const int64_t target_block = frame_block_[obs.target];
      if (host_block >= 0) {
        H_ff[pair_begin_[host_block]].noalias() += J_i.transpose() * J_i;
        g_f->segment<kTangent>(kTangent * host_block).noalias() +=
            J_i.transpose() * f;
        Eigen::Map<Vec8>(&H_pf_[kTangent * slot_of(host_block)]).noalias() +=
            J_i.transpose() * J_inv_dist;
      }
      if (target_block >= 0) {
        H_ff[pair_begin_[target_block]].noalias() += J_j.transpose() * J_j;
        g_f->segment<kTangent>(kTangent * target_block).noalias() +=
            J_j.transpose() * f;
        Eigen::Map<Vec8>(&H_pf_[kTangent * slot_of(target_block)]).noalias() +=
            J_j.transpose() * J_inv_dist;
      }
      if (host_block >= 0 && target_block >= 0) {
        // Lower block (row >= column).
        if (target_block > host_block) {
          H_ff[PairIndex(target_block, host_block)].noalias() +=
              J_j.transpose() * J_i;
        } else {
          H_ff[PairIndex(host_block, target_block)].noalias() +=
              J_i.transpose() * J_j;
        }
      }
    }
    H_pp_[p] = H_pp;
    g_p_[p] = g_p;
  }
  return cost;
}

double NativeSolver::Linearize(int num_threads) {
  for (Mat8& block : H_ff_) block.setZero();
  g_f_.setZero();
  std::fill(H_pf_.begin(), H_pf_.end(), 0.0);
  // Per-point sums are disjoint; the frame blocks are summed per chunk
  // (chunk 0 in place), then in chunk order.
  const size_t num_chunks = NumChunks(points_.size(), num_threads);
  struct FrameSums {
    std::vector<Mat8, Eigen::aligned_allocator<Mat8>> H_ff;
    Eigen::VectorXd g_f;
    double cost = 0.0;
  };
  std::vector<FrameSums> sums(num_chunks);
  ForEachChunk(
      points_.size(), num_chunks, [&](size_t chunk, size_t begin, size_t end) {
        FrameSums& sum = sums[chunk];
        if (chunk == 0) {
          sum.cost = AccumulatePoints(begin, end, H_ff_.data(), &g_f_);
          return;
        }
        sum.H_ff.assign(H_ff_.size(), Mat8::Zero());
        sum.g_f = Eigen::VectorXd::Zero(g_f_.size());
        sum.cost = AccumulatePoints(begin, end, sum.H_ff.data(), &sum.g_f);
      });
  double cost = sums[0].cost;
  for (size_t chunk = 1; chunk < num_chunks; ++chunk) {
    for (size_t pair = 0; pair < H_ff_.size(); ++pair) {
      H_ff_[pair] += sums[chunk].H_ff[pair];
    }
    g_f_ += sums[chunk].g_f;
    cost += sums[chunk].cost;
  }

  // Eq. (8) on the variable frames.
  double penalty_residuals[kPenaltyResiduals];
  PenaltyJacobian J_penalty;
  for (size_t k = 0; k < data_.penalties.size(); ++k) {
    const FramePenalty& penalty = data_.penalties[k];
    const int64_t block = frame_block_[penalty.frame];
    if (block < 0) continue;
    const double* parameters[1] = {data_.frames[penalty.frame].data()};
    double* jacobians[1] = {J_penalty.data()};
    penalty_costs_[k]->Evaluate(parameters, penalty_residuals, jacobians);
    const Eigen::Map<const Eigen::Matrix<double, kPenaltyResiduals, 1>> f(
        penalty_residuals);
    cost += f.squaredNorm();
    const auto J = J_penalty.leftCols<kTangent>();
    H_ff_[pair_begin_[block]].noalias() += J.transpose() * J;
    g_f_.segment<kTangent>(kTangent * block).noalias() += J.transpose() * f;
  }
  return cost;
}

void NativeSolver::Reduce(double lambda, int num_threads) {
  const double min_diagonal = lm_options_.min_lm_diagonal;
  const double max_diagonal = lm_options_.max_lm_diagonal;
  auto damping = [&](double diagonal) {
    return lambda * std::clamp(diagonal, min_diagonal, max_diagonal);
  };
  for (size_t p = 0; p < points_.size(); ++p) {
    H_pp_damped_[p] = H_pp_[p] + damping(H_pp_[p]);
  }
  const int* outer = S_.outerIndexPtr();
  double* values = S_.valuePtr();
  // S(8 r + i, 8 c + k) for the pair (r, c): pair (r, c) is the rank-th
  // block of column c, 8 values per block in each column.
  auto value_of = [&](int64_t pair, int64_t c, int i, int k) -> double& {
    return values[outer[kTangent * c + k] + kTangent * (pair - pair_begin_[c]) +
                  i];
  };
  // Each block column is written by one thread, its points in a fixed
  // order: S and b do not depend on the thread count.
  auto reduce_column = [&](int64_t c) {
    for (int64_t pair = pair_begin_[c]; pair < pair_begin_[c + 1]; ++pair) {
      const Mat8& H = H_ff_[pair];
      for (int k = 0; k < kTangent; ++k) {
        for (int i = 0; i < kTangent; ++i) value_of(pair, c, i, k) = H(i, k);
      }
    }
    const int64_t diagonal_pair = pair_begin_[c];
    for (int k = 0; k < kTangent; ++k) {
      value_of(diagonal_pair, c, k, k) += damping(H_ff_[diagonal_pair](k, k));
    }
    auto b_c = b_.segment<kTangent>(kTangent * c);
    b_c = -g_f_.segment<kTangent>(kTangent * c);
    for (int64_t s = block_slot_begin_[c]; s < block_slot_begin_[c + 1]; ++s) {
      const int64_t col_slot = block_slots_[s];
      const int64_t p = slot_point_[col_slot];
      const double inv_H_pp = 1.0 / H_pp_damped_[p];
      const Eigen::Map<const Vec8> H_fp_col(&H_pf_[kTangent * col_slot]);
      b_c += H_fp_col * (inv_H_pp * g_p_[p]);
      for (int64_t row_slot = point_block_begin_[p];
           row_slot < point_block_begin_[p + 1]; ++row_slot) {
        const int64_t row = point_blocks_[row_slot];
        if (row < c) continue;
        const Eigen::Map<const Vec8> H_fp_row(&H_pf_[kTangent * row_slot]);
        const int64_t pair = PairIndex(row, c);
        for (int k = 0; k < kTangent; ++k) {
          const double scale = inv_H_pp * H_fp_col[k];
          for (int i = 0; i < kTangent; ++i) {
            value_of(pair, c, i, k) -= scale * H_fp_row[i];
          }
        }
      }
    }
  };
  const auto num_blocks = static_cast<size_t>(num_frame_blocks());
  ForEachChunk(num_blocks, NumChunks(num_blocks, num_threads),
               [&](size_t, size_t begin, size_t end) {
                 for (size_t c = begin; c < end; ++c) {
                   reduce_column(static_cast<int64_t>(c));
                 }
               });
}

bool NativeSolver::ComputeStep(double lambda, Eigen::VectorXd* frame_step,
                               Eigen::VectorXd* point_step, int num_threads) {
  Reduce(lambda, num_threads);
  if (!factorization_.Factorize(S_)) return false;
  *frame_step = factorization_.Solve(b_);
  point_step->resize(static_cast<Eigen::Index>(points_.size()));
  // δ_q = −(g_q + H_pf δ_f) / (H_pp + λ D_p).
  ForEachChunk(points_.size(), NumChunks(points_.size(), num_threads),
               [&](size_t, size_t begin, size_t end) {
                 for (size_t p = begin; p < end; ++p) {
                   double rhs = g_p_[p];
                   for (int64_t a = point_block_begin_[p];
                        a < point_block_begin_[p + 1]; ++a) {
                     rhs += Eigen::Map<const Vec8>(&H_pf_[kTangent * a])
                                .dot(frame_step->segment<kTangent>(
                                    kTangent * point_blocks_[a]));
                   }
                   (*point_step)[p] = -rhs / H_pp_damped_[p];
                 }
               });
  return frame_step->allFinite() && point_step->allFinite();
}

double NativeSolver::ModelCostChange(const Eigen::VectorXd& frame_step,
                                     const Eigen::VectorXd& point_step) const {
  // δᵀ JᵀJ δ from the blocks: frame pairs (off-diagonal ones twice), the
  // points' couplings (twice) and their diagonals.
  double quadratic = 0.0;
  const int64_t num_blocks = num_frame_blocks();
  for (int64_t c = 0; c < num_blocks; ++c) {
    const auto step_c = frame_step.segment<kTangent>(kTangent * c);
    for (int64_t pair = pair_begin_[c]; pair < pair_begin_[c + 1]; ++pair) {
      const auto step_r =
          frame_step.segment<kTangent>(kTangent * pair_rows_[pair]);
      const double term = step_r.dot(H_ff_[pair] * step_c);
      quadratic += pair == pair_begin_[c] ? term : 2.0 * term;
    }
  }
  double linear = g_f_.dot(frame_step);
  for (size_t p = 0; p < points_.size(); ++p) {
    const double step_p = point_step[p];
    quadratic += H_pp_[p] * step_p * step_p;
    linear += g_p_[p] * step_p;
    for (int64_t a = point_block_begin_[p]; a < point_block_begin_[p + 1];
         ++a) {
      quadratic +=
          2.0 * step_p *
          Eigen::Map<const Vec8>(&H_pf_[kTangent * a])
              .dot(frame_step.segment<kTangent>(kTangent * point_blocks_[a]));
    }
  }
  return -2.0 * linear - quadratic;
}

double NativeSolver::EvaluateCost(const std::vector<FrameParameters>& frames,
                                  const std::vector<double>& inv_dist,
                                  int num_threads) const {
  const size_t num_chunks = NumChunks(points_.size(), num_threads);
  std::vector<double> partial(num_chunks, 0.0);
  ForEachChunk(
      points_.size(), num_chunks, [&](size_t chunk, size_t begin, size_t end) {
        double residuals[kPatternSize];
        for (size_t p = begin; p < end; ++p) {
          const int64_t q = points_[p];
          const int64_t host = data_.point_hosts[q];
          for (int64_t k = point_obs_begin_[p]; k < point_obs_begin_[p + 1];
               ++k) {
            const PhotometricObservation& obs =
                data_.observations[point_obs_[k]];
            const PhotometricCostFunction cost_function(
                &data_.patches[q], &targets_[obs.target], obs.weight);
            const double* parameters[3] = {
                frames[host].data(), frames[obs.target].data(), &inv_dist[q]};
            cost_function.Evaluate(parameters, residuals, nullptr);
            partial[chunk] +=
                Eigen::Map<const PatternVector>(residuals).squaredNorm();
          }
        }
      });
  double cost = 0.0;
  for (double sum : partial) cost += sum;
  for (const FramePenalty& penalty : data_.penalties) {
    if (frame_block_[penalty.frame] >= 0) {
      cost += FramePenaltyCost(penalty, frames[penalty.frame]);
    }
  }
  return cost;
}

double NativeSolver::fixed_penalty_cost() const {
  double cost = 0.0;
  for (const FramePenalty& penalty : data_.penalties) {
    if (frame_block_[penalty.frame] < 0) {
      cost += FramePenaltyCost(penalty, data_.frames[penalty.frame]);
    }
  }
  return cost;
}

void NativeSolver::Plus(const Eigen::VectorXd& frame_step,
                        const Eigen::VectorXd& point_step,
                        std::vector<FrameParameters>* frames,
                        std::vector<double>* inv_dist) const {
  *frames = data_.frames;
  *inv_dist = data_.inv_dist;
  const FrameManifold manifold;
  for (size_t b = 0; b < block_frames_.size(); ++b) {
    const int64_t i = block_frames_[b];
    manifold.Plus(data_.frames[i].data(), frame_step.data() + kTangent * b,
                  (*frames)[i].data());
  }
  for (size_t p = 0; p < points_.size(); ++p) {
    const int64_t q = points_[p];
    (*inv_dist)[q] = std::max(data_.inv_dist[q] + point_step[p], min_inv_dist_);
  }
}

double NativeSolver::StateNorm() const {
  double squared = 0.0;
  for (int64_t i : block_frames_) {
    for (double x : data_.frames[i]) squared += x * x;
  }
  for (int64_t q : points_) squared += data_.inv_dist[q] * data_.inv_dist[q];
  return std::sqrt(squared);
}

double NativeSolver::StateDistance(const std::vector<FrameParameters>& frames,
                                   const std::vector<double>& inv_dist) const {
  double squared = 0.0;
  for (int64_t i : block_frames_) {
    for (int k = 0; k < kFrameAmbientSize; ++k) {
      const double d = frames[i][k] - data_.frames[i][k];
      squared += d * d;
    }
  }
  for (int64_t q : points_) {
    const double d = inv_dist[q] - data_.inv_dist[q];
    squared += d * d;
  }
  return std::sqrt(squared);
}

double NativeSolver::GradientMaxNorm() const {
  // Ceres' gradient of ½ Σ f² is Jᵀf = g.
  std::vector<FrameParameters> frames;
  std::vector<double> inv_dist;
  Eigen::VectorXd point_gradient(static_cast<Eigen::Index>(points_.size()));
  for (size_t p = 0; p < points_.size(); ++p) point_gradient[p] = g_p_[p];
  Plus(-g_f_, -point_gradient, &frames, &inv_dist);
  double max_norm = 0.0;
  for (int64_t i : block_frames_) {
    for (int k = 0; k < kFrameAmbientSize; ++k) {
      max_norm =
          std::max(max_norm, std::abs(frames[i][k] - data_.frames[i][k]));
    }
  }
  for (int64_t q : points_) {
    max_norm = std::max(max_norm, std::abs(inv_dist[q] - data_.inv_dist[q]));
  }
  return max_norm;
}

PhotometricSolveSummary NativeSolver::Solve(
    const PhotometricSolveOptions& options) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PhotometricSolveOptions: " + why);
  }
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  PhotometricSolveSummary summary;
  const double fixed_cost = fixed_penalty_cost();
  double total_penalty = 0.0;
  for (const FramePenalty& penalty : data_.penalties) {
    total_penalty += FramePenaltyCost(penalty, data_.frames[penalty.frame]);
  }
  summary.initial_penalty_cost = total_penalty;

  auto timed_linearize = [&] {
    const auto t = std::chrono::steady_clock::now();
    const double cost = Linearize(options.num_threads);
    const double seconds = SecondsSince(t);
    summary.evaluation_seconds += seconds;
    summary.jacobian_evaluation_seconds += seconds;
    ++summary.num_jacobian_evaluations;
    return cost;
  };
  double cost = timed_linearize();  // Σ f² of the variable terms
  double state_norm = StateNorm();
  double gradient_max_norm = GradientMaxNorm();
  summary.initial_photometric_cost = cost + fixed_cost - total_penalty;

  double radius = options.initial_trust_region_radius;
  double decrease_factor = 2.0;
  int num_consecutive_invalid = 0;
  Eigen::VectorXd frame_step, point_step;
  std::vector<FrameParameters> candidate_frames;
  std::vector<double> candidate_inv_dist;

  PhotometricIterationRecord record;
  record.cost = record.candidate_cost = cost + fixed_cost;
  record.trust_region_radius = radius;
  // Ceres counts iteration 0 as successful for the gradient test.
  bool successful = true;
  summary.termination_type = ceres::NO_CONVERGENCE;
  for (int iteration = 0;; ++iteration) {
    record.iteration = iteration;
    record.time_seconds = SecondsSince(start);
    record.cpu_seconds = ProcessCpuSeconds() - cpu_start;
    summary.iterations.push_back(record);
    // Ceres' FinalizeIterationAndCheckIfMinimizerCanContinue, in order.
    if (options.max_successful_iterations > 0 &&
        summary.num_successful_iterations >=
            options.max_successful_iterations) {
      summary.termination_type = ceres::USER_SUCCESS;
      summary.message = "Stopped after max_successful_iterations steps.";
      break;
    }
    if (iteration >= options.max_iterations) {
      summary.message = "Maximum number of iterations reached.";
      break;
    }
    if (successful && gradient_max_norm <= options.gradient_tolerance) {
      summary.termination_type = ceres::CONVERGENCE;
      summary.message = "Gradient tolerance reached.";
      break;
    }
    if (radius <= lm_options_.min_trust_region_radius) {
      summary.termination_type = ceres::CONVERGENCE;
      summary.message = "Minimum trust region radius reached.";
      break;
    }

    const double lambda = 1.0 / radius;
    record = PhotometricIterationRecord();
    successful = false;
    const auto solve_start = std::chrono::steady_clock::now();
    const bool solved =
        ComputeStep(lambda, &frame_step, &point_step, options.num_threads);
    summary.linear_solver_seconds += SecondsSince(solve_start);
    const double model_cost_change =
        solved ? ModelCostChange(frame_step, point_step) : 0.0;
    if (!(model_cost_change > 0.0)) {
      // An invalid step: rejected with no cost change (StepIsInvalid).
      if (++num_consecutive_invalid >=
          lm_options_.max_num_consecutive_invalid_steps) {
        summary.termination_type = ceres::FAILURE;
        summary.message = "Too many consecutive invalid steps.";
        break;
      }
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      record.cost = record.candidate_cost = cost + fixed_cost;
      record.trust_region_radius = radius;
      continue;
    }
    num_consecutive_invalid = 0;

    Plus(frame_step, point_step, &candidate_frames, &candidate_inv_dist);
    const auto evaluation_start = std::chrono::steady_clock::now();
    const double candidate_cost =
        EvaluateCost(candidate_frames, candidate_inv_dist, options.num_threads);
    summary.evaluation_seconds += SecondsSince(evaluation_start);
    ++summary.num_residual_evaluations;
    record.step_norm = StateDistance(candidate_frames, candidate_inv_dist);
    // Ceres returns on these two without recording the iteration.
    if (record.step_norm <= options.parameter_tolerance *
                                (state_norm + options.parameter_tolerance)) {
      summary.termination_type = ceres::CONVERGENCE;
      summary.message = "Parameter tolerance reached.";
      break;
    }
    if (std::abs(cost - candidate_cost) <= options.function_tolerance * cost) {
      summary.termination_type = ceres::CONVERGENCE;
      summary.message = "Function tolerance reached.";
      break;
    }
    const double relative_decrease =
        (cost - candidate_cost) / model_cost_change;
    record.candidate_cost = candidate_cost + fixed_cost;
    if (relative_decrease > lm_options_.min_relative_decrease) {
      data_.frames = std::move(candidate_frames);
      data_.inv_dist = std::move(candidate_inv_dist);
      cost = timed_linearize();
      state_norm = StateNorm();
      gradient_max_norm = GradientMaxNorm();
      successful = true;
      ++summary.num_successful_iterations;
      summary.last_successful_lambda = lambda;
      summary.min_successful_lambda =
          summary.num_successful_iterations == 1
              ? lambda
              : std::min(summary.min_successful_lambda, lambda);
      // LevenbergMarquardtStrategy::StepAccepted.
      radius = std::min(
          lm_options_.max_trust_region_radius,
          radius / std::max(1.0 / 3.0,
                            1.0 - std::pow(2.0 * relative_decrease - 1.0, 3)));
      decrease_factor = 2.0;
    } else {
      radius /= decrease_factor;
      decrease_factor *= 2.0;
    }
    record.successful = successful;
    record.cost = cost + fixed_cost;
    record.trust_region_radius = radius;
  }

  summary.num_iterations = static_cast<int>(summary.iterations.size()) - 1;
  summary.total_seconds = SecondsSince(start);
  summary.final_penalty_cost = 0.0;
  for (const FramePenalty& penalty : data_.penalties) {
    summary.final_penalty_cost +=
        FramePenaltyCost(penalty, data_.frames[penalty.frame]);
  }
  summary.final_photometric_cost =
      cost + fixed_cost - summary.final_penalty_cost;
  if (options.count_invalid_pixels) {
    const PhotometricCostSummary final_cost = EvaluatePhotometricCost(
        data_.camera, images_, data_.frames, data_.patches, data_.inv_dist,
        data_.observations, options_, options.num_threads);
    summary.num_out_of_image = final_cost.num_out_of_image;
    summary.num_behind_camera = final_cost.num_behind_camera;
  }
  return summary;
}

}  // namespace dpba
