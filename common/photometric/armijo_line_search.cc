#include "common/photometric/armijo_line_search.h"

#include <cmath>
#include <stdexcept>

#include "common/util/options.h"

namespace dpba {

bool ArmijoOptions::Check(std::string* why) const {
  return CheckField(sufficient_decrease > 0.0 && sufficient_decrease < 1.0,
                    "sufficient_decrease", "in (0, 1)", sufficient_decrease,
                    why) &&
         CheckFields(max_contraction > 0.0 &&
                         max_contraction < min_contraction &&
                         min_contraction < 1.0,
                     {{"max_contraction", max_contraction},
                      {"min_contraction", min_contraction}},
                     "0 < max_contraction < min_contraction < 1", why) &&
         CheckField(min_step_size > 0.0, "min_step_size", "> 0", min_step_size,
                    why) &&
         CheckField(max_iterations >= 1, "max_iterations", ">= 1",
                    max_iterations, why);
}

double MinimizeInterpolatingPolynomial(double phi_0, double slope, double alpha,
                                       double phi, double previous_alpha,
                                       double previous_phi, double low,
                                       double high) {
  // p(t) = phi_0 + slope t + c2 t² + c3 t³.
  double c2 = 0.0;
  double c3 = 0.0;
  const double r = phi - phi_0 - slope * alpha;
  if (previous_alpha > 0.0) {
    const double a = alpha;
    const double b = previous_alpha;
    const double s = previous_phi - phi_0 - slope * b;
    const double determinant = a * a * b * b * (b - a);
    c2 = (r * b * b * b - s * a * a * a) / determinant;
    c3 = (s * a * a - r * b * b) / determinant;
  } else {
    c2 = r / (alpha * alpha);
  }
  auto value = [&](double t) {
    return phi_0 + t * (slope + t * (c2 + t * c3));
  };
  double best = low;
  double best_value = value(low);
  auto consider = [&](double t) {
    if (!(t >= low && t <= high)) return;
    const double v = value(t);
    if (v < best_value) {
      best = t;
      best_value = v;
    }
  };
  consider(high);
  // The roots of p'(t) = slope + 2 c2 t + 3 c3 t².
  if (c3 == 0.0) {
    if (c2 != 0.0) consider(-slope / (2.0 * c2));
  } else {
    const double discriminant = 4.0 * c2 * c2 - 12.0 * c3 * slope;
    if (discriminant >= 0.0) {
      const double root = std::sqrt(discriminant);
      consider((-2.0 * c2 + root) / (6.0 * c3));
      consider((-2.0 * c2 - root) / (6.0 * c3));
    }
  }
  return best;
}

std::optional<double> ArmijoStepSize(double phi_0, double slope,
                                     double step_max_norm,
                                     const std::function<double(double)>& phi,
                                     const ArmijoOptions& options) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("ArmijoOptions: " + why);
  }
  auto sufficient = [&](double alpha, double value) {
    return value <= phi_0 + options.sufficient_decrease * alpha * slope;
  };
  double alpha = 1.0;
  double value = phi(alpha);
  double previous_alpha = 0.0;
  double previous_value = 0.0;
  for (int iteration = 1; !sufficient(alpha, value); ++iteration) {
    if (iteration >= options.max_iterations) return std::nullopt;
    const double next = MinimizeInterpolatingPolynomial(
        phi_0, slope, alpha, value, previous_alpha, previous_value,
        options.max_contraction * alpha, options.min_contraction * alpha);
    if (next * step_max_norm < options.min_step_size) return std::nullopt;
    previous_alpha = alpha;
    previous_value = value;
    alpha = next;
    value = phi(alpha);
  }
  return alpha;
}

}  // namespace dpba
