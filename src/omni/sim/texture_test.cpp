// Texture tests: the four-wide noise sums give the bits of the octave-by-octave reference.
#include "omni/sim/texture.hpp"

#include <gtest/gtest.h>

#include "omni/sim/random.hpp"

namespace omni::sim {
namespace {

// fbm with more than four octaves takes the scalar reference path. With a footprint that fades
// out octave m and every finer one, it sums the same m octaves as the four-wide path does with
// m octaves: the two must agree to the bit.
TEST(Texture, FourWideFbmGivesTheBitsOfTheOctaveByOctaveSum) {
  Random rng(5);
  for (int m = 1; m <= 4; ++m)
    for (int i = 0; i < 5000; ++i) {
      const float x = float(rng.uniform(-30, 30)), y = float(rng.uniform(-30, 30));
      const float base = float(rng.uniform(0.05, 6.0));
      const auto seed = std::uint32_t(rng.bits());
      // Octave m (wavelength base / 2^m) unresolved, octave m - 1 resolved.
      const float fp = std::ldexp(base, -(m + 1)) * float(rng.uniform(1.0, 1.99));
      const float four_wide = fbm(x, y, seed, base, m, fp);
      ASSERT_EQ(four_wide, fbm(x, y, seed, base, 6, fp)) << "m " << m << " i " << i;
      ASSERT_NE(four_wide, 0.0f);
    }
  // Nothing resolved: no noise.
  EXPECT_EQ(fbm(1.3f, 2.7f, 7, 0.1f, 3, 1.0f), 0.0f);
}

}  // namespace
}  // namespace omni::sim
