// Ceres' projected Armijo line search along a trust-region step, as Ceres'
// TrustRegionMinimizer runs it for problems with bounds (here d_q >=
// min_inv_dist; the central pba's solve, docs/design.md "Solver"), with
// quadratic interpolation: φ(α) is the cost at x ⊞ α δ with the bounds
// applied, φ(0) and φ'(0) = gᵀδ known. The step size starts at 1; while
// φ(α) > φ(0) + c α φ'(0), the next α minimises over
// [max_contraction α, min_contraction α] the polynomial through φ(0),
// φ'(0) and φ(α) (a quadratic), and after the first contraction also the
// previous sample (a cubic).
#pragma once

#include <functional>
#include <optional>
#include <string>

namespace dpba {

// Ceres' defaults (Solver::Options line_search_*, *_line_search_step_*).
struct ArmijoOptions {
  double sufficient_decrease = 1e-4;  // c, in (0, 1)
  double max_contraction = 1e-3;      // in (0, min_contraction)
  double min_contraction = 0.6;       // in (max_contraction, 1)
  // A step size times the step's max-norm below it ends the search.
  double min_step_size = 1e-9;  // > 0
  int max_iterations = 20;      // contractions + 1, >= 1

  bool Check(std::string* why) const;
};

// The step size the search ends on: φ(α) satisfies the Armijo condition;
// nullopt when it fails (max_iterations reached or the step too small).
// phi(1) is evaluated first; the last phi evaluated is at the returned α.
// Throws std::invalid_argument on failed options.
std::optional<double> ArmijoStepSize(double phi_0, double slope,
                                     double step_max_norm,
                                     const std::function<double(double)>& phi,
                                     const ArmijoOptions& options = {});

// The minimiser over [low, high] of the polynomial p with p(0) = phi_0,
// p'(0) = slope, p(alpha) = phi and, when previous_alpha > 0,
// p(previous_alpha) = previous_phi: the smallest of p at both ends and at
// its stationary points inside.
double MinimizeInterpolatingPolynomial(double phi_0, double slope, double alpha,
                                       double phi, double previous_alpha,
                                       double previous_phi, double low,
                                       double high);

}  // namespace dpba
