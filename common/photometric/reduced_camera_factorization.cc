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
  } else {
    ldlt_.analyzePattern(S);
  }
}

bool ReducedCameraFactorization::Factorize(
    const Eigen::SparseMatrix<double>& S) {
  if (cholmod_) {
    cholmod_->llt.factorize(S);
    return cholmod_->llt.info() == Eigen::Success;
  }
  ldlt_.factorize(S);
  return ldlt_.info() == Eigen::Success;
}

Eigen::VectorXd ReducedCameraFactorization::Solve(
    const Eigen::VectorXd& rhs) const {
  if (cholmod_) return cholmod_->llt.solve(rhs);
  return ldlt_.solve(rhs);
}

}  // namespace dpba
