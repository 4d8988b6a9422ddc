// Random vectors and gauges for the consensus and local-update tests.
#pragma once

#include <random>

#include "common/geometry/geometry.h"
#include "common/partition/consensus.h"

namespace dpba::test_support {

// Each coordinate N(0, sigma²), drawn x, y, z in that order.
Vec3 RandomVector(double sigma, std::mt19937* rng);

// A gauge ξ (eq. 11-12): rotation ~0.5 rad, translation ~1, scale in
// [e^-0.7, e^0.7], brightness offset ~0.2.
Gauge RandomGauge(std::mt19937* rng);

}  // namespace dpba::test_support
