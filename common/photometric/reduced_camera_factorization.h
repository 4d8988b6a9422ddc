// The sparse Cholesky factorisation of the native solver's reduced camera
// system (native_solver.h).
#pragma once

#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "common/photometric/photometric_problem.h"

namespace dpba {

// The sparse Cholesky of the reduced camera system: the pattern is analysed
// once (fill-reducing ordering and symbolic factorisation), each LM step
// only factors numerically. kEigen: Eigen's simplicial LDLᵀ (AMD
// ordering), or its dense blocked LLᵀ when at least kDenseFraction of the
// lower triangle's pattern is filled (every frame pair co-visible, as on
// small real maps, where the simplicial factorisation is several times
// slower); kSuiteSparse: CHOLMOD's supernodal LLᵀ. The matrix holds the
// lower triangle; entries above the diagonal are ignored.
class ReducedCameraFactorization {
 public:
  explicit ReducedCameraFactorization(SparseLibrary library);
  ~ReducedCameraFactorization();
  ReducedCameraFactorization(const ReducedCameraFactorization&) = delete;
  ReducedCameraFactorization& operator=(const ReducedCameraFactorization&) =
      delete;

  static constexpr double kDenseFraction = 0.5;

  SparseLibrary library() const { return library_; }
  void AnalyzePattern(const Eigen::SparseMatrix<double>& S);
  // false when the factorisation fails (not positive definite).
  bool Factorize(const Eigen::SparseMatrix<double>& S);
  Eigen::VectorXd Solve(const Eigen::VectorXd& rhs) const;

 private:
  struct Cholmod;
  SparseLibrary library_;
  bool dense_ = false;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> dense_llt_;
  std::unique_ptr<Cholmod> cholmod_;
};

}  // namespace dpba
