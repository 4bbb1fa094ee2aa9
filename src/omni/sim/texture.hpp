#pragma once
// Procedural textures: band-limited value noise (octaves finer than the pixel footprint fade out,
// so distant surfaces do not alias and both cameras see the same pattern) and the patterns of
// warehouse surfaces. Everything is evaluated in the primitive's local frame, so textures move
// with their object and are identical in the left and right images.
#include <cstdint>
#include <vector>

#include "omni/sim/vec.hpp"

namespace omni::sim {

enum class Pattern : std::uint8_t {
  kPlain,      // colour a with fine noise
  kCardboard,  // carton: fibres, tape across the top, labels with barcodes on the sides
  kWood,       // pallet planks with gaps
  kHazard,     // diagonal black/yellow stripes
  kChecker,    // calibration board (a: white, b: black); scale = square size
  kVest,       // high-visibility vest: a with reflective bands b
  kUpright,    // rack upright: painted steel with punched holes
  kMesh,       // wire mesh deck / overhead guard
  kWrap,       // stretch-wrapped load: boxes seen through glossy film
  kHead,       // hair on top and back (b), skin in front (a)
  kStripes,    // clothing stripes a/b
  kPlaid,      // clothing checks a/b
  kRibbed,     // barrel: rings
  kWall,       // panels with a painted lower band
  kCeiling,    // roof with beams
  kCone,       // traffic cone: orange with a white band
  kMetal,      // brushed metal with scratches
};

struct Material {
  Pattern pattern = Pattern::kPlain;
  V3 a{0.5f, 0.5f, 0.5f}, b{0.1f, 0.1f, 0.1f};  // linear albedo colours
  float scale = 1.0f;                           // pattern size, m
  float noise = 0.08f;                          // fine noise amplitude
  float u0 = 0,
        v0 = 0;  // pattern offsets (the board: half its squares, so corners fall on the grid)
};

// Value noise in [-1, 1].
float value_noise(float x, float y, std::uint32_t seed);
float value_noise3(float x, float y, float z, std::uint32_t seed);
// Sum of `octaves` octaves from wavelength `base` m down by halves, each faded out as its
// wavelength nears the footprint (m); roughly in [-1, 1].
float fbm(float x, float y, std::uint32_t seed, float base, int octaves, float footprint);

// The albedo of a material at a local point with a local normal; footprint: pixel size there (m).
// The vectors by reference: by value, their packed registers went through the stack (and the
// tracer passes the primitive's own half).
V3 albedo(const Material& m, const V3& point, const V3& normal, const V3& half, std::uint32_t seed,
          float footprint);

// The parts of fbm that depend only on its seed and base wavelength, worked out once for a
// noise layer that is evaluated at many points (the floor's): per octave lane, the wavelength,
// its inverse and where in the lattice table the octave reads.
struct NoiseLayer {
  NoiseLayer() = default;
  NoiseLayer(std::uint32_t seed, float base, int octaves);
  alignas(16) float wl[4] = {}, inv[4] = {};
  alignas(16) std::int32_t sx[4] = {}, sy[4] = {};
  int octaves = 0;  // at most 4
};

struct Lane {
  float x0, y0, x1, y1, half_width;
  V3 color;
  bool dashed;
};

// The concrete floor: noise, stains, tyre marks, joints and painted lanes.
class FloorTexture {
 public:
  explicit FloorTexture(std::uint32_t seed = 1);
  float brightness = 0.5f, texture = 1.0f, joint_spacing = 6.0f;
  void add_lane(const Lane& lane);
  const std::vector<Lane>& lanes() const { return lanes_; }
  std::uint32_t seed() const { return seed_; }
  V3 albedo(float x, float y, float footprint) const;

 private:
  // The lanes' bounds (the ends' minimum and maximum) four lanes at a time, for a four-wide
  // bounding test before the distance; unused lanes never pass it.
  struct LaneBounds4 {
    float lo_x[4], hi_x[4], lo_y[4], hi_y[4], half_width[4];
  };
  std::uint32_t seed_;
  std::vector<Lane> lanes_;
  std::vector<LaneBounds4> lane_bounds_;
  // Concrete stains, trowel marks and aggregate; worn paint and its grain on the lanes.
  NoiseLayer stains_, trowel_, aggregate_, wear_, paint_;
};

}  // namespace omni::sim
