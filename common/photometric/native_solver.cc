#include "common/photometric/native_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <utility>

#include "common/photometric/armijo_line_search.h"
#include "common/util/options.h"
#include "common/util/parallel.h"
#include "common/util/timer.h"

namespace dpba {
namespace {

constexpr int kTangent = kFrameTangentSize;
using RowJacobian =
    Eigen::Matrix<double, kPatternSize, kFrameAmbientSize, Eigen::RowMajor>;
using PenaltyJacobian = Eigen::Matrix<double, kPenaltyResiduals,
                                      kFrameAmbientSize, Eigen::RowMajor>;
using PatternVector = Eigen::Matrix<double, kPatternSize, 1>;

// Points per task of the per-point loops.
constexpr size_t kPointGrain = 4096;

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

NativeSolver::NativeSolver(PhotometricProblemData* data,
                           const std::vector<PhotometricTarget>* targets,
                           double min_inv_dist,
                           const NativeLmOptions& lm_options)
    : data_(*data),
      targets_(*targets),
      min_inv_dist_(min_inv_dist),
      lm_options_(lm_options) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!lm_options_.Check(&why)) {
    throw std::invalid_argument("NativeSolver: NativeLmOptions: " + why);
  }
  if (targets_.size() != data_.frames.size()) {
    throw std::invalid_argument("NativeSolver: need one target per frame");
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

  // Each point's observations, in observation order (counting sort).
  const size_t num_all_points = data_.inv_dist.size();
  std::vector<int64_t> obs_begin(num_all_points + 1, 0);
  for (const PhotometricObservation& obs : data_.observations) {
    ++obs_begin[obs.point + 1];
  }
  for (size_t q = 0; q < num_all_points; ++q) obs_begin[q + 1] += obs_begin[q];
  std::vector<int64_t> obs_of_point(data_.observations.size());
  {
    std::vector<int64_t> next(obs_begin.begin(), obs_begin.end() - 1);
    for (size_t n = 0; n < data_.observations.size(); ++n) {
      obs_of_point[next[data_.observations[n].point]++] =
          static_cast<int64_t>(n);
    }
  }
  // The points in some observation, grouped by host (stable in index).
  for (size_t q = 0; q < num_all_points; ++q) {
    if (obs_begin[q + 1] > obs_begin[q]) {
      points_.push_back(static_cast<int64_t>(q));
    }
  }
  std::stable_sort(points_.begin(), points_.end(),
                   [this](int64_t p, int64_t q) {
                     return data_.point_hosts[p] < data_.point_hosts[q];
                   });

  const int64_t num_blocks = num_frame_blocks();
  // Block pairs (row >= column) as row * num_blocks + column; deduplicated
  // per host group, then over all.
  std::vector<int64_t> pairs, group_pairs;
  for (int64_t b = 0; b < num_blocks; ++b) pairs.push_back(b * num_blocks + b);
  // The host group's observations with their target frames.
  std::vector<std::pair<int64_t, TargetObservation>> group_obs;
  point_block_begin_.push_back(0);
  for (size_t p = 0; p < points_.size(); ++p) {
    const int64_t q = points_[p];
    const int64_t host = data_.point_hosts[q];
    if (p == 0 || data_.point_hosts[points_[p - 1]] != host) {
      group_host_.push_back(host);
      group_point_begin_.push_back(static_cast<int64_t>(p));
      group_target_begin_.push_back(
          static_cast<int64_t>(group_targets_.size()));
    }
    const auto first_block = static_cast<int64_t>(point_blocks_.size());
    auto add_block = [&](int64_t frame) {
      const int64_t block = frame_block_[frame];
      if (block < 0) return;
      if (std::find(point_blocks_.begin() + first_block, point_blocks_.end(),
                    block) == point_blocks_.end()) {
        point_blocks_.push_back(block);
      }
    };
    add_block(host);
    for (int64_t k = obs_begin[q]; k < obs_begin[q + 1]; ++k) {
      add_block(data_.observations[obs_of_point[k]].target);
    }
    for (int64_t k = obs_begin[q]; k < obs_begin[q + 1]; ++k) {
      const int64_t n = obs_of_point[k];
      const int64_t target = data_.observations[n].target;
      const int64_t target_block = frame_block_[target];
      const int64_t target_slot =
          target_block < 0 ? -1
                           : std::find(point_blocks_.begin() + first_block,
                                       point_blocks_.end(), target_block) -
                                 point_blocks_.begin();
      group_obs.emplace_back(
          target, TargetObservation{n, static_cast<int64_t>(p), target_slot});
    }
    point_block_begin_.push_back(static_cast<int64_t>(point_blocks_.size()));
    slot_point_.resize(point_blocks_.size(), static_cast<int64_t>(p));
    // Eliminating the point couples all its frames pairwise.
    for (auto a = point_blocks_.begin() + first_block; a != point_blocks_.end();
         ++a) {
      for (auto b = a + 1; b != point_blocks_.end(); ++b) {
        group_pairs.push_back(std::max(*a, *b) * num_blocks + std::min(*a, *b));
      }
    }
    const bool group_ends =
        p + 1 == points_.size() || data_.point_hosts[points_[p + 1]] != host;
    if (!group_ends) continue;
    std::sort(group_pairs.begin(), group_pairs.end());
    group_pairs.erase(std::unique(group_pairs.begin(), group_pairs.end()),
                      group_pairs.end());
    pairs.insert(pairs.end(), group_pairs.begin(), group_pairs.end());
    group_pairs.clear();
    // By target frame, each target's in point order.
    std::stable_sort(
        group_obs.begin(), group_obs.end(),
        [](const auto& x, const auto& y) { return x.first < y.first; });
    for (size_t k = 0; k < group_obs.size(); ++k) {
      if (k == 0 || group_obs[k].first != group_obs[k - 1].first) {
        group_targets_.push_back(group_obs[k].first);
        target_obs_begin_.push_back(static_cast<int64_t>(target_obs_.size()));
      }
      target_obs_.push_back(group_obs[k].second);
    }
    group_obs.clear();
  }
  group_point_begin_.push_back(static_cast<int64_t>(points_.size()));
  group_target_begin_.push_back(static_cast<int64_t>(group_targets_.size()));
  target_obs_begin_.push_back(static_cast<int64_t>(target_obs_.size()));
  std::vector<int64_t>().swap(obs_of_point);
  std::sort(pairs.begin(), pairs.end(), [num_blocks](int64_t x, int64_t y) {
    // By column, then row.
    return std::make_pair(x % num_blocks, x / num_blocks) <
           std::make_pair(y % num_blocks, y / num_blocks);
  });
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  pair_begin_.assign(num_blocks + 1, 0);
  for (int64_t pair : pairs) {
    ++pair_begin_[pair % num_blocks + 1];
    pair_rows_.push_back(pair / num_blocks);
  }
  for (int64_t c = 0; c < num_blocks; ++c) pair_begin_[c + 1] += pair_begin_[c];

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

  // S's pattern: per pair an 8x8 block (full on the diagonal), column-major
  // so that block column c's pairs are consecutive in every column.
  const int64_t size = kTangent * num_blocks;
  S_.resize(size, size);
  // Without a free frame (a refit of points only) S is empty, and Eigen's
  // reserve would read past its empty outer index.
  if (num_blocks > 0) {
    std::vector<int> column_sizes(static_cast<size_t>(size));
    for (int64_t c = 0; c < num_blocks; ++c) {
      for (int col = 0; col < kTangent; ++col) {
        column_sizes[kTangent * c + col] =
            static_cast<int>(kTangent * (pair_begin_[c + 1] - pair_begin_[c]));
      }
    }
    S_.reserve(column_sizes);
    for (int64_t c = 0; c < num_blocks; ++c) {
      for (int col = 0; col < kTangent; ++col) {
        for (int64_t k = pair_begin_[c]; k < pair_begin_[c + 1]; ++k) {
          for (int row = 0; row < kTangent; ++row) {
            S_.insert(kTangent * pair_rows_[k] + row, kTangent * c + col) = 0.0;
          }
        }
      }
    }
  }
  S_.makeCompressed();
  factorization_ =
      std::make_unique<ReducedCameraFactorization>(SparseLibrary::kEigen);
  factorization_->AnalyzePattern(S_);

  H_ff_.resize(pair_rows_.size());
  g_f_.resize(size);
  b_.resize(size);
  H_pp_.resize(points_.size());
  g_p_.resize(points_.size());
  H_pp_damped_.resize(points_.size());
  H_pf_.resize(kTangent * point_blocks_.size());
  host_sums_.resize(group_host_.size());
  target_sums_.resize(group_targets_.size());
  group_cost_.resize(group_host_.size());
  structure_seconds_ = SecondsSince(start);
}

int64_t NativeSolver::PairIndex(int64_t row_block, int64_t col_block) const {
  const auto first = pair_rows_.begin() + pair_begin_[col_block];
  const auto last = pair_rows_.begin() + pair_begin_[col_block + 1];
  return std::lower_bound(first, last, row_block) - pair_rows_.begin();
}

double NativeSolver::AccumulateGroup(size_t g) {
  const int64_t host = group_host_[g];
  const int64_t host_block = frame_block_[host];
  HostSums& host_sums = host_sums_[g];
  host_sums.H_host.setZero();
  host_sums.g_host.setZero();
  for (int64_t p = group_point_begin_[g]; p < group_point_begin_[g + 1]; ++p) {
    H_pp_[p] = 0.0;
    g_p_[p] = 0.0;
    std::fill(H_pf_.begin() + kTangent * point_block_begin_[p],
              H_pf_.begin() + kTangent * point_block_begin_[p + 1], 0.0);
  }
  double cost = 0.0;
  PatternVector f, J_inv_dist;
  RowJacobian J_target;
  for (int64_t e = group_target_begin_[g]; e < group_target_begin_[g + 1];
       ++e) {
    const int64_t target = group_targets_[e];
    const bool target_variable = frame_block_[target] >= 0;
    const bool frames_variable = target_variable || host_block >= 0;
    const HostTargetPose pose(data_.frames[host].data(),
                              data_.frames[target].data());
    const Mat8 host_from_target = pose.HostFromTarget();
    Mat8 H_target = Mat8::Zero();
    Vec8 g_target = Vec8::Zero();
    const int64_t end = target_obs_begin_[e + 1];
    for (int64_t k = target_obs_begin_[e]; k < end; ++k) {
      if (k + 1 < end) {
        const int64_t next = points_[target_obs_[k + 1].point];
        PrefetchPhotometricPatch(data_.patches[next], targets_[target], pose,
                                 data_.inv_dist[next]);
      }
      const TargetObservation& entry = target_obs_[k];
      const int64_t p = entry.point;
      const int64_t q = points_[p];
      const PhotometricPixelCounts counts = EvaluatePhotometricPatch(
          data_.patches[q], targets_[target],
          std::sqrt(data_.observations[entry.observation].weight), pose,
          data_.inv_dist[q], f.data(), nullptr,
          frames_variable ? J_target.data() : nullptr, J_inv_dist.data());
      photometric_internal::CountInvalid(targets_[target].stats,
                                         counts.num_out_of_image,
                                         counts.num_behind_camera);
      cost += f.squaredNorm();
      H_pp_[p] += J_inv_dist.squaredNorm();
      g_p_[p] += J_inv_dist.dot(f);
      if (!frames_variable) continue;
      // Frame columns: the first 8 of 9 (FrameManifold's tangent).
      const auto J_j = J_target.leftCols<kTangent>();
      // lazyProduct: Eigen would run its general matrix products, built for
      // large sizes, on these 8x8 ones.
      H_target.noalias() += J_j.transpose().lazyProduct(J_j);
      g_target.noalias() += J_j.transpose().lazyProduct(f);
      const Vec8 H_target_point = J_j.transpose().lazyProduct(J_inv_dist);
      if (target_variable) {
        Eigen::Map<Vec8>(&H_pf_[kTangent * entry.target_slot]) +=
            H_target_point;
      }
      if (host_block >= 0) {
        Eigen::Map<Vec8>(&H_pf_[kTangent * point_block_begin_[p]]).noalias() +=
            host_from_target.lazyProduct(H_target_point);
      }
    }
    TargetSums& target_sums = target_sums_[e];
    target_sums.H_target = H_target;
    target_sums.g_target = g_target;
    if (host_block < 0) continue;
    target_sums.H_target_host.noalias() =
        H_target.lazyProduct(host_from_target.transpose());
    host_sums.H_host.noalias() +=
        host_from_target.lazyProduct(target_sums.H_target_host);
    host_sums.g_host.noalias() += host_from_target.lazyProduct(g_target);
  }
  return cost;
}

double NativeSolver::Linearize(int num_threads) {
  ParallelFor(group_host_.size(), num_threads,
              [&](size_t g, size_t) { group_cost_[g] = AccumulateGroup(g); });

  // The hosts' frame sums, in host order.
  for (Mat8& block : H_ff_) block.setZero();
  g_f_.setZero();
  double cost = 0.0;
  for (size_t g = 0; g < group_host_.size(); ++g) {
    cost += group_cost_[g];
    const int64_t host_block = frame_block_[group_host_[g]];
    if (host_block >= 0) {
      H_ff_[pair_begin_[host_block]] += host_sums_[g].H_host;
      g_f_.segment<kTangent>(kTangent * host_block) += host_sums_[g].g_host;
    }
    for (int64_t e = group_target_begin_[g]; e < group_target_begin_[g + 1];
         ++e) {
      const int64_t target_block = frame_block_[group_targets_[e]];
      if (target_block < 0) continue;
      const TargetSums& sums = target_sums_[e];
      H_ff_[pair_begin_[target_block]] += sums.H_target;
      g_f_.segment<kTangent>(kTangent * target_block) += sums.g_target;
      if (host_block < 0) continue;
      // Lower block (row >= column).
      if (target_block > host_block) {
        H_ff_[PairIndex(target_block, host_block)] += sums.H_target_host;
      } else {
        H_ff_[PairIndex(host_block, target_block)] +=
            sums.H_target_host.transpose();
      }
    }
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
  // Block column c of S holds its pairs' 8x8 blocks stacked: the block of
  // its rank-th pair starts 8 rank values into the column, each of the 8
  // columns 8 × (pairs of c) values long.
  using BlockMap = Eigen::Map<Mat8, Eigen::Unaligned, Eigen::OuterStride<>>;
  // Each block column is one task, its points in a fixed order. Per thread,
  // the pair of each row block in the column at hand.
  std::vector<std::vector<int64_t>> row_pairs(
      static_cast<size_t>(num_threads),
      std::vector<int64_t>(static_cast<size_t>(num_frame_blocks())));
  auto reduce_column = [&](int64_t c, std::vector<int64_t>* row_pair) {
    double* column = values + outer[kTangent * c];
    const Eigen::OuterStride<> stride(outer[kTangent * c + 1] -
                                      outer[kTangent * c]);
    auto block = [&](int64_t pair) {
      return BlockMap(column + kTangent * (pair - pair_begin_[c]), stride);
    };
    for (int64_t pair = pair_begin_[c]; pair < pair_begin_[c + 1]; ++pair) {
      block(pair) = H_ff_[pair];
      (*row_pair)[pair_rows_[pair]] = pair;
    }
    BlockMap diagonal = block(pair_begin_[c]);
    for (int k = 0; k < kTangent; ++k) {
      diagonal(k, k) += damping(H_ff_[pair_begin_[c]](k, k));
    }
    // Summed locally: neighbouring columns' entries of b share cache lines.
    Vec8 b_c = -g_f_.segment<kTangent>(kTangent * c);
    for (int64_t s = block_slot_begin_[c]; s < block_slot_begin_[c + 1]; ++s) {
      const int64_t col_slot = block_slots_[s];
      const int64_t p = slot_point_[col_slot];
      const Vec8 scaled_col =
          Eigen::Map<const Vec8>(&H_pf_[kTangent * col_slot]) / H_pp_damped_[p];
      b_c += scaled_col * g_p_[p];
      for (int64_t row_slot = point_block_begin_[p];
           row_slot < point_block_begin_[p + 1]; ++row_slot) {
        const int64_t row = point_blocks_[row_slot];
        if (row < c) continue;
        block((*row_pair)[row]).noalias() -=
            Eigen::Map<const Vec8>(&H_pf_[kTangent * row_slot]) *
            scaled_col.transpose();
      }
    }
    b_.segment<kTangent>(kTangent * c) = b_c;
  };
  ParallelFor(static_cast<size_t>(num_frame_blocks()), num_threads,
              [&](size_t c, size_t thread) {
                reduce_column(static_cast<int64_t>(c), &row_pairs[thread]);
              });
}

bool NativeSolver::ComputeStep(double lambda, Eigen::VectorXd* frame_step,
                               Eigen::VectorXd* point_step, int num_threads,
                               PhotometricSolveSummary* timings) {
  auto start = std::chrono::steady_clock::now();
  auto lap = [&start, timings](double PhotometricSolveSummary::*seconds) {
    if (timings != nullptr) timings->*seconds += SecondsSince(start);
    start = std::chrono::steady_clock::now();
  };
  Reduce(lambda, num_threads);
  lap(&PhotometricSolveSummary::schur_seconds);
  const bool factored = factorization_->Factorize(S_);
  if (factored) *frame_step = factorization_->Solve(b_);
  lap(&PhotometricSolveSummary::factorization_seconds);
  if (!factored) return false;
  point_step->resize(static_cast<Eigen::Index>(points_.size()));
  // δ_q = −(g_q + H_pf δ_f) / (H_pp + λ D_p).
  ParallelFor(NumGrains(points_.size(), kPointGrain), num_threads,
              [&](size_t grain, size_t) {
                const size_t end =
                    std::min(points_.size(), (grain + 1) * kPointGrain);
                for (size_t p = grain * kPointGrain; p < end; ++p) {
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
  lap(&PhotometricSolveSummary::back_substitution_seconds);
  return frame_step->allFinite() && point_step->allFinite();
}

double NativeSolver::GradientDot(const Eigen::VectorXd& frame_step,
                                 const Eigen::VectorXd& point_step) const {
  double dot = g_f_.dot(frame_step);
  for (size_t p = 0; p < points_.size(); ++p) dot += g_p_[p] * point_step[p];
  return dot;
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
  for (size_t p = 0; p < points_.size(); ++p) {
    const double step_p = point_step[p];
    quadratic += H_pp_[p] * step_p * step_p;
    for (int64_t a = point_block_begin_[p]; a < point_block_begin_[p + 1];
         ++a) {
      quadratic +=
          2.0 * step_p *
          Eigen::Map<const Vec8>(&H_pf_[kTangent * a])
              .dot(frame_step.segment<kTangent>(kTangent * point_blocks_[a]));
    }
  }
  return -2.0 * GradientDot(frame_step, point_step) - quadratic;
}

double NativeSolver::EvaluateCost(const std::vector<FrameParameters>& frames,
                                  const std::vector<double>& inv_dist,
                                  int num_threads) {
  ParallelFor(group_host_.size(), num_threads, [&](size_t g, size_t) {
    const int64_t host = group_host_[g];
    double cost = 0.0;
    PatternVector f;
    for (int64_t e = group_target_begin_[g]; e < group_target_begin_[g + 1];
         ++e) {
      const int64_t target = group_targets_[e];
      const HostTargetPose pose(frames[host].data(), frames[target].data());
      const int64_t end = target_obs_begin_[e + 1];
      for (int64_t k = target_obs_begin_[e]; k < end; ++k) {
        if (k + 1 < end) {
          const int64_t next = points_[target_obs_[k + 1].point];
          PrefetchPhotometricPatch(data_.patches[next], targets_[target], pose,
                                   inv_dist[next]);
        }
        const TargetObservation& entry = target_obs_[k];
        const int64_t q = points_[entry.point];
        const PhotometricPixelCounts counts = EvaluatePhotometricPatch(
            data_.patches[q], targets_[target],
            std::sqrt(data_.observations[entry.observation].weight), pose,
            inv_dist[q], f.data());
        photometric_internal::CountInvalid(targets_[target].stats,
                                           counts.num_out_of_image,
                                           counts.num_behind_camera);
        cost += f.squaredNorm();
      }
    }
    group_cost_[g] = cost;
  });
  double cost = 0.0;
  for (double group_cost : group_cost_) cost += group_cost;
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

double NativeSolver::EvaluateCandidate(const Eigen::VectorXd& frame_step,
                                       const Eigen::VectorXd& point_step,
                                       double cost,
                                       const PhotometricSolveOptions& options,
                                       std::vector<FrameParameters>* frames,
                                       std::vector<double>* inv_dist,
                                       PhotometricSolveSummary* summary) {
  // Σ f² at x ⊞ α δ, into *frames and *inv_dist.
  auto evaluate = [&](double alpha) {
    Plus(alpha * frame_step, alpha * point_step, frames, inv_dist);
    const auto start = std::chrono::steady_clock::now();
    const double value =
        EvaluateCost(*frames, *inv_dist, options.linear_system.num_threads);
    summary->evaluation_seconds += SecondsSince(start);
    ++summary->num_residual_evaluations;
    return value;
  };
  if (!options.line_search) return evaluate(1.0);

  // φ in Ceres' units: ½ Σ f², φ'(0) = gᵀδ.
  const double slope = GradientDot(frame_step, point_step);
  double step_max_norm = 0.0;
  if (frame_step.size() > 0) {
    step_max_norm = frame_step.lpNorm<Eigen::Infinity>();
  }
  if (point_step.size() > 0) {
    step_max_norm =
        std::max(step_max_norm, point_step.lpNorm<Eigen::Infinity>());
  }
  double full_step_cost = 0.0;
  double last_alpha = 0.0;
  double last_cost = 0.0;
  const std::optional<double> alpha =
      ArmijoStepSize(0.5 * cost, slope, step_max_norm, [&](double step_size) {
        last_alpha = step_size;
        last_cost = evaluate(step_size);
        if (step_size == 1.0) full_step_cost = last_cost;
        return 0.5 * last_cost;
      });
  if (alpha && *alpha == last_alpha) return last_cost;
  // A failed search keeps the full step, as Ceres does.
  Plus(frame_step, point_step, frames, inv_dist);
  return full_step_cost;
}

PhotometricSolveSummary NativeSolver::Solve(
    const PhotometricSolveOptions& options,
    const std::function<void(const PhotometricIterationRecord&)>&
        on_iteration) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PhotometricSolveOptions: " + why);
  }
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  PhotometricSolveSummary summary;
  if (factorization_->library() != options.linear_system.sparse_library) {
    factorization_ = std::make_unique<ReducedCameraFactorization>(
        options.linear_system.sparse_library);
    factorization_->AnalyzePattern(S_);
    summary.preprocessor_seconds = SecondsSince(start);
  }
  const double fixed_cost = fixed_penalty_cost();
  const double total_penalty = TotalPenaltyCost(data_.penalties, data_.frames);
  summary.initial_penalty_cost = total_penalty;

  auto timed_linearize = [&] {
    const auto t = std::chrono::steady_clock::now();
    const double cost = Linearize(options.linear_system.num_threads);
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
    if (on_iteration) on_iteration(record);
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
        ComputeStep(lambda, &frame_step, &point_step,
                    options.linear_system.num_threads, &summary);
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

    const double candidate_cost =
        EvaluateCandidate(frame_step, point_step, cost, options,
                          &candidate_frames, &candidate_inv_dist, &summary);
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
      successful = true;
      ++summary.num_successful_iterations;
      // The solve ends here on its iteration limits: the new state's cost
      // is the candidate's, and its Jacobians would go unused.
      const bool last = iteration + 1 >= options.max_iterations ||
                        (options.max_successful_iterations > 0 &&
                         summary.num_successful_iterations >=
                             options.max_successful_iterations);
      if (last) {
        cost = candidate_cost;
      } else {
        cost = timed_linearize();
        state_norm = StateNorm();
        gradient_max_norm = GradientMaxNorm();
      }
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
  summary.final_penalty_cost = TotalPenaltyCost(data_.penalties, data_.frames);
  summary.final_photometric_cost =
      cost + fixed_cost - summary.final_penalty_cost;
  return summary;
}

}  // namespace dpba
