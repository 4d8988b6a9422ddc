// Deterministic random numbers for point selection, the synthetic scene
// generator and the odometry drift. Every random decision draws from a
// stream keyed by (seed, purpose, index), so results do not depend on
// evaluation order or thread count, and changing one part of a scene (say,
// the number of keyframes) leaves the streams of the other parts unchanged. The
// distributions are implemented here, not taken from <random>, so the output is
// the same with every standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "common/geometry/geometry.h"

namespace dpba {

// SplitMix64 finaliser: a bijective 64-bit mix.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// The purposes of the random streams.
enum class Stream : uint64_t {
  kScene = 1,
  kPhotometric = 2,
  kDrift = 3,
  kPoints = 4,
  kLoops = 5,
  kImageNoise = 6,
  kPointNoise = 7,
  kFrameNoise = 8,
};

inline uint64_t StreamSeed(uint64_t seed, Stream stream, uint64_t index) {
  return Mix64(Mix64(seed ^ Mix64(static_cast<uint64_t>(stream))) + index);
}

// Uniform in [0, 1) from the top 53 bits of a 64-bit value.
inline double ToUnit(uint64_t bits) {
  return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0);
}

// Standard normal from two 64-bit values (Box-Muller).
inline double ToGaussian(uint64_t bits1, uint64_t bits2) {
  const double u1 = 1.0 - ToUnit(bits1);  // (0, 1]
  const double u2 = ToUnit(bits2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

class Rng {
 public:
  Rng(uint64_t seed, Stream stream, uint64_t index)
      : engine_(StreamSeed(seed, stream, index)) {}

  double Uniform() { return ToUnit(engine_()); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  double Gaussian() {
    const uint64_t a = engine_();
    return ToGaussian(a, engine_());
  }
  Vec3 Gaussian3() {
    const double x = Gaussian();
    const double y = Gaussian();
    return Vec3(x, y, Gaussian());
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace dpba
