#pragma once
// Seeded randomness that is identical on every standard library: std::mt19937_64 with our own
// mapping to ranges (std::uniform_real_distribution's output is implementation-defined), and
// counter-based hashes for per-pixel noise so that results do not depend on thread scheduling.
#include <cmath>
#include <cstdint>
#include <random>

#include "omni/core/random.hpp"

namespace omni::sim {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  // [0, 1)
  double uniform() { return double(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // [lo, hi]
  int integer(int lo, int hi) {
    return lo + int(std::uint64_t(engine_() >> 11) % std::uint64_t(hi - lo + 1));
  }
  bool chance(double p) { return uniform() < p; }
  double normal() {  // Box-Muller
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  std::uint64_t bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

using ::omni::mix64;  // splitmix64's finaliser (core/random.hpp)

inline std::uint32_t hash32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

}  // namespace omni::sim
