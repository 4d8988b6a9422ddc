#include "common/photometric/armijo_line_search.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/check_message.h"

namespace dpba {
namespace {

TEST(MinimizeInterpolatingPolynomial, FindsTheQuadraticsMinimum) {
  // p(t) = 1 - 2 t + 3 t², minimum at 1/3; p(1) = 2.
  EXPECT_NEAR(
      MinimizeInterpolatingPolynomial(1.0, -2.0, 1.0, 2.0, 0.0, 0.0, 1e-3, 0.6),
      1.0 / 3.0, 1e-15);
  // The minimum outside the interval: the nearer end.
  EXPECT_DOUBLE_EQ(
      MinimizeInterpolatingPolynomial(1.0, -2.0, 1.0, 2.0, 0.0, 0.0, 0.5, 0.6),
      0.5);
}

TEST(MinimizeInterpolatingPolynomial, FitsACubicThroughThreeSamples) {
  // p(t) = 2 - t + t² - 4 t³, sampled at 0.5 and 1: p'(t) = -1 + 2 t -
  // 12 t² < 0 everywhere, so the minimum is the upper end.
  auto p = [](double t) { return 2.0 - t + t * t - 4.0 * t * t * t; };
  EXPECT_NEAR(MinimizeInterpolatingPolynomial(2.0, -1.0, 0.5, p(0.5), 1.0,
                                              p(1.0), 0.01, 0.3),
              0.3, 1e-15);
  // p(t) = 1 - t + 3 t³: p'(t) = 0 at t = 1/3.
  auto q = [](double t) { return 1.0 - t + 3.0 * t * t * t; };
  EXPECT_NEAR(MinimizeInterpolatingPolynomial(1.0, -1.0, 0.6, q(0.6), 1.0,
                                              q(1.0), 1e-3, 0.5),
              1.0 / 3.0, 1e-12);
}

TEST(ArmijoStepSize, KeepsAFullStepThatDecreasesEnough) {
  std::vector<double> evaluated;
  const auto alpha = ArmijoStepSize(1.0, -2.0, 1.0, [&](double t) {
    evaluated.push_back(t);
    return 1.0 - 2.0 * t + 0.5 * t * t;
  });
  ASSERT_TRUE(alpha);
  EXPECT_EQ(*alpha, 1.0);
  EXPECT_EQ(evaluated, std::vector<double>{1.0});
}

TEST(ArmijoStepSize, ShortensAStepThatOvershoots) {
  // φ(t) = 1 - 2 t + 10 t²: φ(1) = 9 > 1; the quadratic through φ(0),
  // φ'(0) and φ(1) is φ itself, minimised at 0.1, inside [1e-3, 0.6].
  std::vector<double> evaluated;
  const auto alpha = ArmijoStepSize(1.0, -2.0, 1.0, [&](double t) {
    evaluated.push_back(t);
    return 1.0 - 2.0 * t + 10.0 * t * t;
  });
  ASSERT_TRUE(alpha);
  EXPECT_NEAR(*alpha, 0.1, 1e-15);
  ASSERT_EQ(evaluated.size(), 2u);
  EXPECT_EQ(evaluated.back(), *alpha);
}

TEST(ArmijoStepSize, FailsWhenNoStepDecreases) {
  // An ascent direction: every step raises φ; the search contracts until
  // the step is below min_step_size or max_iterations is reached.
  int evaluations = 0;
  ArmijoOptions options;
  const auto alpha = ArmijoStepSize(
      1.0, -1.0, 1.0,
      [&](double t) {
        ++evaluations;
        return 1.0 + t;
      },
      options);
  EXPECT_FALSE(alpha);
  EXPECT_LE(evaluations, options.max_iterations);
  ArmijoOptions bad;
  bad.min_contraction = 2.0;
  EXPECT_THROW(ArmijoStepSize(
                   1.0, -1.0, 1.0, [](double) { return 0.0; }, bad),
               std::invalid_argument);
  EXPECT_TRUE(test_support::CheckRejects(bad, "min_contraction"));
}

}  // namespace
}  // namespace dpba
