// PhotometricProblem's two solvers as a test parameter: the values, their
// names in test names, and how gtest prints them (test listings and the
// CTest names).
#pragma once

#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "common/photometric/photometric_problem.h"

namespace dpba {

inline void PrintTo(PhotometricSolver solver, std::ostream* os) {
  *os << ToString(solver);
}

namespace test_support {

inline auto BothSolvers() {
  return ::testing::Values(PhotometricSolver::kNative,
                           PhotometricSolver::kCeres);
}

inline std::string SolverName(
    const ::testing::TestParamInfo<PhotometricSolver>& info) {
  return ToString(info.param);
}

}  // namespace test_support
}  // namespace dpba
