#include "common/partition/consensus.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/partition/decomposition.h"
#include "common/photometric/map_problem.h"

namespace dpba {
namespace {

TEST(ConsensusOptions, DefaultsAreTable4) {
  const ConsensusOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
  EXPECT_EQ(options.rho0, 1e2);
  EXPECT_EQ(options.alpha_rotation, 1.0);
  EXPECT_EQ(options.alpha_translation, 1.0);
  EXPECT_EQ(options.alpha_a, 1.0);
  EXPECT_EQ(options.alpha_b, 0.02);
  EXPECT_EQ(options.beta, 1.06);
  EXPECT_EQ(options.max_inner_iterations, 5);
  EXPECT_TRUE(options.gauge);
}

TEST(ConsensusOptions, CheckRejectsEachBadValueNamingKeyAndValue) {
  struct Case {
    void (*set)(ConsensusOptions*);
    std::string message;
  };
  const Case cases[] = {
      {[](ConsensusOptions* o) { o->rho0 = 0.0; },
       "rho0 must be > 0 and finite, got 0"},
      {[](ConsensusOptions* o) { o->alpha_rotation = -1.0; },
       "alpha_rotation must be > 0 and finite, got -1"},
      {[](ConsensusOptions* o) { o->alpha_translation = 0.0; },
       "alpha_translation must be > 0 and finite, got 0"},
      {[](ConsensusOptions* o) { o->alpha_a = -0.5; },
       "alpha_a must be > 0 and finite, got -0.5"},
      {[](ConsensusOptions* o) { o->alpha_b = 0.0; },
       "alpha_b must be > 0 and finite, got 0"},
      {[](ConsensusOptions* o) { o->beta = 0.9; },
       "beta must be >= 1 and finite, got 0.9"},
      {[](ConsensusOptions* o) { o->max_inner_iterations = 0; },
       "max_inner_iterations must be >= 1, got 0"},
      {[](ConsensusOptions* o) { o->scale_tolerance = -1e-3; },
       "scale_tolerance must be in [0, 1), got -0.001"},
      {[](ConsensusOptions* o) { o->scale_tolerance = 1.0; },
       "scale_tolerance must be in [0, 1), got 1"},
  };
  for (const Case& c : cases) {
    ConsensusOptions options;
    c.set(&options);
    std::string why;
    EXPECT_FALSE(options.Check(&why)) << c.message;
    EXPECT_EQ(why, c.message);
  }
  ConsensusOptions infinite;
  infinite.rho0 = INFINITY;
  std::string why;
  EXPECT_FALSE(infinite.Check(&why));
  EXPECT_EQ(why.rfind("rho0 must be > 0 and finite, got ", 0), 0u) << why;
}

// The paper's Fig. 4 (as in decomposition_test.cc): F^1 = {0, 1},
// F^2 = {2, 3, 4}; C^1 = {0, 1, 2} with 4 residuals, C^2 = {1, 2, 3, 4}
// with 4.
Decomposition Figure4Decomposition() {
  ProblemStructure structure;
  structure.num_frames = 5;
  structure.point_hosts = {0, 1, 2, 3, 1, 0};
  structure.observations = {{0, 0, 1, 1.0}, {1, 1, 2, 1.0}, {1, 4, 0, 1.0},
                            {2, 2, 3, 1.0}, {2, 2, 1, 1.0}, {3, 3, 2, 1.0}};
  return Decompose(structure, {0, 0, 1, 1, 1}, 2);
}

TEST(ConsensusKappa, AveragesOverAllLocalFrameCopies) {
  const Decomposition decomposition = Figure4Decomposition();
  // Σ_l 2 |residuals of l| / Σ_l |C^l| = (8 + 8) / (3 + 4), not the mean of
  // the per-cluster values (8/3 + 2) / 2.
  EXPECT_DOUBLE_EQ(ConsensusKappa(decomposition), 16.0 / 7.0);
  EXPECT_EQ(ConsensusKappa(Decomposition()), 0.0);
}

TEST(ConsensusPenaltyWeights, ScaleWithKappaAlphaAndBeta) {
  const ConsensusOptions options;
  const PenaltyWeights rho = ConsensusPenaltyWeights(options, 2.5, 0);
  EXPECT_DOUBLE_EQ(rho.rotation, 250.0);
  EXPECT_DOUBLE_EQ(rho.translation, 250.0);
  EXPECT_DOUBLE_EQ(rho.a, 250.0);
  EXPECT_DOUBLE_EQ(rho.b, 5.0);
  const PenaltyWeights grown = ConsensusPenaltyWeights(options, 2.5, 250);
  // ρ0 β^250 ≈ 2.1e8 (Table 4).
  EXPECT_NEAR(grown.rotation / 2.5, 2.1e8, 0.05e8);
  EXPECT_DOUBLE_EQ(grown.b / grown.rotation, 0.02);
}

}  // namespace
}  // namespace dpba
