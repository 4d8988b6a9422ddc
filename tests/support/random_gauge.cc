#include "tests/support/random_gauge.h"

#include <cmath>

namespace dpba::test_support {

Vec3 RandomVector(double sigma, std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  const double x = normal(*rng);
  const double y = normal(*rng);
  const double z = normal(*rng);
  return Vec3(x, y, z);
}

Gauge RandomGauge(std::mt19937* rng) {
  std::uniform_real_distribution<double> log_scale(-0.7, 0.7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Gauge gauge;
  gauge.R_tilde = ExpSO3(RandomVector(0.5, rng)).toRotationMatrix();
  gauge.t_tilde = RandomVector(1.0, rng);
  gauge.s_tilde = std::exp(log_scale(*rng));
  gauge.a_tilde = 0.2 * normal(*rng);
  return gauge;
}

}  // namespace dpba::test_support
