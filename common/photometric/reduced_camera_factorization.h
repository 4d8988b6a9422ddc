// The sparse Cholesky factorisation of the native solver's reduced camera
// system (native_solver.h).
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "common/photometric/photometric_problem.h"

namespace dpba {

// The sparse Cholesky of the reduced camera system: the pattern is analysed
// once (fill-reducing ordering and symbolic factorisation), each LM step
// only factors numerically. kEigen: Eigen's simplicial LDLᵀ (AMD
// ordering); kSuiteSparse: CHOLMOD's supernodal LLᵀ. The matrix holds the
// lower triangle; entries above the diagonal are ignored.
class ReducedCameraFactorization {
 public:
  explicit ReducedCameraFactorization(SparseLibrary library);
  ~ReducedCameraFactorization();
  ReducedCameraFactorization(const ReducedCameraFactorization&) = delete;
  ReducedCameraFactorization& operator=(const ReducedCameraFactorization&) =
      delete;

  SparseLibrary library() const { return library_; }
  void AnalyzePattern(const Eigen::SparseMatrix<double>& S);
  // false when the factorisation fails (not positive definite).
  bool Factorize(const Eigen::SparseMatrix<double>& S);
  Eigen::VectorXd Solve(const Eigen::VectorXd& rhs) const;

 private:
  struct Cholmod;
  SparseLibrary library_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
  std::unique_ptr<Cholmod> cholmod_;
};

}  // namespace dpba
