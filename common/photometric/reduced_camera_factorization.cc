#include "common/photometric/reduced_camera_factorization.h"

#include <Eigen/CholmodSupport>

namespace dpba {

struct ReducedCameraFactorization::Cholmod {
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
};

ReducedCameraFactorization::ReducedCameraFactorization(SparseLibrary library)
    : library_(library) {
  if (library_ == SparseLibrary::kSuiteSparse) {
    cholmod_ = std::make_unique<Cholmod>();
  }
}

ReducedCameraFactorization::~ReducedCameraFactorization() = default;

void ReducedCameraFactorization::AnalyzePattern(
    const Eigen::SparseMatrix<double>& S) {
  if (cholmod_) {
    cholmod_->llt.analyzePattern(S);
    return;
  }
  int64_t lower_entries = 0;
  for (int col = 0; col < S.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(S, col); it; ++it) {
      if (it.row() >= col) ++lower_entries;
    }
  }
  const double n = static_cast<double>(S.rows());
  dense_ = lower_entries >= kDenseFraction * n * (n + 1.0) / 2.0;
  if (!dense_) ldlt_.analyzePattern(S);
}

bool ReducedCameraFactorization::Factorize(
    const Eigen::SparseMatrix<double>& S) {
  if (cholmod_) {
    cholmod_->llt.factorize(S);
    return cholmod_->llt.info() == Eigen::Success;
  }
  if (dense_) {
    dense_llt_.compute(Eigen::MatrixXd(S));
    return dense_llt_.info() == Eigen::Success;
  }
  ldlt_.factorize(S);
  return ldlt_.info() == Eigen::Success;
}

Eigen::VectorXd ReducedCameraFactorization::Solve(
    const Eigen::VectorXd& rhs) const {
  if (cholmod_) return cholmod_->llt.solve(rhs);
  if (dense_) return dense_llt_.solve(rhs);
  return ldlt_.solve(rhs);
}

}  // namespace dpba
