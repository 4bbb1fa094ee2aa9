#include "omni/sim/texture.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

#include "omni/core/error.hpp"
#include "omni/sim/random.hpp"

namespace omni::sim {

namespace {

// floor(v) as an int where |v| < 2^31: one SSE4.1 round and a conversion.
inline int ifloor(float v) { return int(std::floor(v)); }
inline float smooth(float t) { return t * t * (3 - 2 * t); }
// Lattice values come from a 256 x 256 table (a hash would cost four multiplies a corner); the
// seed shifts where in the table an octave reads, and octaves are rotated, so the 256-cell period
// never shows.
struct LatticeTable {
  float v[256 * 256];
  LatticeTable() {
    for (std::uint32_t i = 0; i < 256 * 256; ++i)
      v[i] = float(hash32(i * 0x9e3779b9u + 0x1234567u)) * (2.0f / 4294967296.0f) - 1.0f;
  }
};
const LatticeTable kLattice;
inline float lattice(int x, int y, std::uint32_t seed) {
  const std::uint32_t sx = seed & 255u, sy = (seed >> 8) & 255u;
  return kLattice.v[((std::uint32_t(y) + sy) & 255u) * 256u + ((std::uint32_t(x) + sx) & 255u)];
}
inline float lattice3(int x, int y, int z, std::uint32_t seed) {
  const std::uint32_t h = hash32(std::uint32_t(x) * 0x8da6b343u ^ std::uint32_t(y) * 0xd8163841u ^
                                 std::uint32_t(z) * 0xcb1ab31fu ^ seed);
  return float(h) * (2.0f / 4294967296.0f) - 1.0f;
}
inline float fract(float v) { return v - std::floor(v); }
inline float clamp01(float v) { return std::clamp(v, 0.0f, 1.0f); }
// Weight of a feature of size `size` seen with a pixel footprint: 1 when well resolved, 0 when
// below two pixels (so it averages out instead of aliasing).
inline float resolve(float size, float footprint) { return clamp01(size / footprint - 1.0f); }
// A filtered step of a band |d| < half: coverage of the band over the footprint.
inline float band(float d, float half, float footprint) {
  const float w = std::max(footprint, 1e-4f);
  return clamp01((half - std::fabs(d)) / w + 0.5f);
}
// Box-filtered square wave in [0, 1] (0.5 when unresolved): 1 on the first half of each period.
inline float square_wave(float u, float fw) {
  if (fw > 1.0f) return 0.5f;
  auto integral = [](float x) {
    const float f = fract(x);
    return float(ifloor(x)) * 0.5f + std::min(f, 0.5f);
  };
  if (fw < 1e-4f) return fract(u) < 0.5f ? 1.0f : 0.0f;
  return (integral(u + fw * 0.5f) - integral(u - fw * 0.5f)) / fw;
}
// Nearest point of two local axes other than the normal's dominant one, for planar patterns.
inline void plane_coords(V3 p, V3 n, float& u, float& v, int& axis) {
  const V3 a = vabs(n);
  if (a.z >= a.x && a.z >= a.y) {
    u = p.x, v = p.y, axis = 2;
  } else if (a.x >= a.y) {
    u = p.y, v = p.z, axis = 0;
  } else {
    u = p.x, v = p.z, axis = 1;
  }
}

}  // namespace

float value_noise(float x, float y, std::uint32_t seed) {
  const int xi = ifloor(x), yi = ifloor(y);
  const float fx = smooth(x - float(xi)), fy = smooth(y - float(yi));
  seed = hash32(seed);
  const std::uint32_t sx = seed & 255u, sy = (seed >> 8) & 255u;
  const std::uint32_t x0 = (std::uint32_t(xi) + sx) & 255u, x1 = (x0 + 1) & 255u;
  const std::uint32_t y0 = ((std::uint32_t(yi) + sy) & 255u) * 256u, y1 = (y0 + 256u) & 0xffffu;
  const float a = kLattice.v[y0 + x0], b = kLattice.v[y0 + x1];
  const float c = kLattice.v[y1 + x0], d = kLattice.v[y1 + x1];
  return a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy;
}

float value_noise3(float x, float y, float z, std::uint32_t seed) {
  const int xi = ifloor(x), yi = ifloor(y), zi = ifloor(z);
  const float fx = smooth(x - float(xi)), fy = smooth(y - float(yi)), fz = smooth(z - float(zi));
  auto layer = [&](int zz) {
    const float a = lattice3(xi, yi, zz, seed), b = lattice3(xi + 1, yi, zz, seed);
    const float c = lattice3(xi, yi + 1, zz, seed), d = lattice3(xi + 1, yi + 1, zz, seed);
    return a + (b - a) * fx + (c - a) * fy + (a - b - c + d) * fx * fy;
  };
  const float l0 = layer(zi), l1 = layer(zi + 1);
  return l0 + (l1 - l0) * fz;
}

namespace {

// The reference form of fbm, one octave after another; fbm below computes the same numbers four
// octaves at a time.
float fbm_scalar(float x, float y, std::uint32_t seed, float base, int octaves, float footprint) {
  float sum = 0, amp = 1, norm = 0, wl = base;
  for (int o = 0; o < octaves; ++o) {
    const float w = resolve(wl, 2 * footprint);
    if (w <= 0) break;
    // Rotate each octave a little so lattice rows do not line up.
    const float inv = 1.0f / wl;
    const float u = (x * 0.8f - y * 0.6f) * inv + 17.1f * float(o), v = (x * 0.6f + y * 0.8f) * inv;
    sum += amp * w * value_noise(u, v, seed + std::uint32_t(o) * 101u);
    norm += amp;
    amp *= 0.6f;
    wl *= 0.5f;
    std::swap(x, y);
  }
  return norm > 0 ? sum / norm * 1.6f : 0.0f;
}

// Per-octave constants, lane o: amplitude 0.6^o, wavelength scale 2^-o, the octave's offset.
struct OctaveLanes {
  float amp[4], scale[4], offset[4];
  OctaveLanes() {
    float a = 1, s = 1;
    for (int o = 0; o < 4; ++o) {
      amp[o] = a;
      scale[o] = s;
      offset[o] = 17.1f * float(o);
      a *= 0.6f;
      s *= 0.5f;
    }
  }
};
const OctaveLanes kOctaves;

inline __m128i hash32x4(__m128i x) {
  x = _mm_xor_si128(x, _mm_srli_epi32(x, 16));
  x = _mm_mullo_epi32(x, _mm_set1_epi32(0x7feb352d));
  x = _mm_xor_si128(x, _mm_srli_epi32(x, 15));
  x = _mm_mullo_epi32(x, _mm_set1_epi32(int(0x846ca68bu)));
  return _mm_xor_si128(x, _mm_srli_epi32(x, 16));
}
inline __m128 smooth4(__m128 t) {
  return _mm_mul_ps(_mm_mul_ps(t, t), _mm_sub_ps(_mm_set1_ps(3), _mm_mul_ps(_mm_set1_ps(2), t)));
}

}  // namespace

namespace {

// Each lattice cell's bilinear coefficients side by side, from its corners a = (x, y),
// b = (x + 1, y), c = (x, y + 1), d = (x + 1, y + 1): a, b - a, c - a, a - b - c + d, worked out
// as value_noise does, so the same bits. One load gives an octave's four (1 MiB; the floor's
// neighbouring pixels share cells).
struct LatticeQuads {
  alignas(16) float v[256 * 256][4];
  LatticeQuads() {
    for (std::uint32_t y = 0; y < 256; ++y)
      for (std::uint32_t x = 0; x < 256; ++x) {
        const std::uint32_t x1 = (x + 1) & 255u, y1 = (y + 1) & 255u;
        const float a = kLattice.v[y * 256 + x], b = kLattice.v[y * 256 + x1];
        const float c = kLattice.v[y1 * 256 + x], d = kLattice.v[y1 * 256 + x1];
        float* q = v[y * 256 + x];
        q[0] = a;
        q[1] = b - a;
        q[2] = c - a;
        q[3] = a - b - c + d;
      }
  }
};
const LatticeQuads kQuads;

// Sums of the first n octave amplitudes, added in fbm_scalar's order.
struct OctaveNorms {
  float norm[5] = {};
  OctaveNorms() {
    for (int n = 1; n <= 4; ++n) norm[n] = norm[n - 1] + kOctaves.amp[n - 1];
  }
};
const OctaveNorms kNorms;

// A point's coordinates rotated for every octave lane (odd octaves swap x and y), before the
// octave's scale: the same for every layer evaluated there.
struct RotatedPoint {
  __m128 u, v;
};
inline RotatedPoint rotate_octaves(float x, float y) {
  const __m128 xs = _mm_setr_ps(x, y, x, y), ys = _mm_setr_ps(y, x, y, x);
  return {_mm_sub_ps(_mm_mul_ps(xs, _mm_set1_ps(0.8f)), _mm_mul_ps(ys, _mm_set1_ps(0.6f))),
          _mm_add_ps(_mm_mul_ps(xs, _mm_set1_ps(0.6f)), _mm_mul_ps(ys, _mm_set1_ps(0.8f)))};
}

// What depends on the seed and base wavelength alone, per octave lane (see NoiseLayer).
struct OctaveSetup {
  __m128 wl, inv;
  __m128i sx, sy;
  int octaves;
};
inline OctaveSetup octave_setup(std::uint32_t seed, float base, int octaves) {
  const __m128 wl = _mm_mul_ps(_mm_set1_ps(base), _mm_loadu_ps(kOctaves.scale));
  // value_noise's hash of seed + 101 o says where in the table octave o reads.
  const __m128i h =
      hash32x4(_mm_add_epi32(_mm_set1_epi32(int(seed)), _mm_setr_epi32(0, 101, 202, 303)));
  const __m128i m255 = _mm_set1_epi32(255);
  return {wl, _mm_div_ps(_mm_set1_ps(1), wl), _mm_and_si128(h, m255),
          _mm_and_si128(_mm_srli_epi32(h, 8), m255), octaves};
}
inline OctaveSetup octave_setup(const NoiseLayer& l) {
  return {_mm_load_ps(l.wl), _mm_load_ps(l.inv),
          _mm_load_si128(reinterpret_cast<const __m128i*>(l.sx)),
          _mm_load_si128(reinterpret_cast<const __m128i*>(l.sy)), l.octaves};
}

// fbm at a rotated point, octave o in lane o: the same operations in the same order as
// fbm_scalar, so the same bits. Always inline: as a call its setup and point go through memory,
// a fifth of its cost.
[[gnu::always_inline]] inline float fbm_octaves(const OctaveSetup& layer, const RotatedPoint& p,
                                                float footprint) {
  const __m128 wl = layer.wl;
  const __m128 fp2 = _mm_set1_ps(2 * footprint);
  const __m128 w = _mm_min_ps(
      _mm_max_ps(_mm_sub_ps(_mm_div_ps(wl, fp2), _mm_set1_ps(1)), _mm_setzero_ps()),
      _mm_set1_ps(1));
  // Octaves run while their weight is positive (the weights fall with the wavelength).
  const int positive = _mm_movemask_ps(_mm_cmpgt_ps(w, _mm_setzero_ps()));
  const int n = std::min(__builtin_ctz(~unsigned(positive)), layer.octaves);
  if (n == 0) return 0.0f;
  const __m128 u = _mm_add_ps(_mm_mul_ps(p.u, layer.inv), _mm_loadu_ps(kOctaves.offset));
  const __m128 v = _mm_mul_ps(p.v, layer.inv);
  // value_noise, four at once.
  // floor as a float (SSE4.1), then its integer: ifloor's numbers where |u|, |v| < 2^31.
  const __m128 uf = _mm_floor_ps(u), vf = _mm_floor_ps(v);
  const __m128 fx = smooth4(_mm_sub_ps(u, uf));
  const __m128 fy = smooth4(_mm_sub_ps(v, vf));
  const __m128i x = _mm_add_epi32(_mm_cvttps_epi32(uf), layer.sx);
  const __m128i y = _mm_add_epi32(_mm_cvttps_epi32(vf), layer.sy);
  // Byte offsets of the cells' quads (16 bytes a cell, 256 cells a row), so the loads need no
  // shifts; unsigned, so they need no sign extension either. Shifting the low byte to the top and
  // back down takes it mod 256 without a mask constant.
  alignas(16) std::uint32_t at[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(at),
                  _mm_add_epi32(_mm_srli_epi32(_mm_slli_epi32(y, 24), 12),
                                _mm_srli_epi32(_mm_slli_epi32(x, 24), 20)));
  const char* quads = reinterpret_cast<const char*>(kQuads.v);
  // Octave o's coefficients in row o, transposed: a, b - a, c - a, a - b - c + d of every octave.
  __m128 a = _mm_load_ps(reinterpret_cast<const float*>(quads + at[0]));
  __m128 ba = _mm_load_ps(reinterpret_cast<const float*>(quads + at[1]));
  __m128 ca = _mm_load_ps(reinterpret_cast<const float*>(quads + at[2]));
  __m128 abcd = _mm_load_ps(reinterpret_cast<const float*>(quads + at[3]));
  _MM_TRANSPOSE4_PS(a, ba, ca, abcd);
  // a + (b - a) fx + (c - a) fy + (a - b - c + d) fx fy, left to right.
  __m128 vn = _mm_add_ps(a, _mm_mul_ps(ba, fx));
  vn = _mm_add_ps(vn, _mm_mul_ps(ca, fy));
  vn = _mm_add_ps(vn, _mm_mul_ps(_mm_mul_ps(abcd, fx), fy));
  // The octaves past n add +-0: up to the layer's octaves their weight is +0 (the weights fall
  // with the wavelength), past it the mask's; a sum that starts at +0 is never -0, so adding +-0
  // changes nothing: the same sum as fbm_scalar's without a loop. Masking by the layer's count,
  // not n, makes the mask a constant where the count is one.
  const __m128 used = _mm_castsi128_ps(
      _mm_cmplt_epi32(_mm_setr_epi32(0, 1, 2, 3), _mm_set1_epi32(layer.octaves)));
  const __m128 term =
      _mm_and_ps(_mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(kOctaves.amp), w), vn), used);
  // (((0 + term 0) + term 1) + term 2) + term 3 in lane 0, the terms shuffled down.
  __m128 sum4 = _mm_add_ss(_mm_setzero_ps(), term);
  sum4 = _mm_add_ss(sum4, _mm_movehdup_ps(term));
  sum4 = _mm_add_ss(sum4, _mm_movehl_ps(term, term));
  sum4 = _mm_add_ss(sum4, _mm_shuffle_ps(term, term, _MM_SHUFFLE(3, 3, 3, 3)));
  const float sum = _mm_cvtss_f32(sum4);
  return sum / kNorms.norm[n] * 1.6f;
}

// fbm's per-octave wavelengths and their inverses for one base wavelength, worked out once
// (octave_setup's operations, so the same bits): each of albedo's noise layers has a fixed base.
struct Wavelengths {
  __m128 wl, inv;
};
Wavelengths wavelengths(float base) {
  const __m128 wl = _mm_mul_ps(_mm_set1_ps(base), _mm_loadu_ps(kOctaves.scale));
  return {wl, _mm_div_ps(_mm_set1_ps(1), wl)};
}
const Wavelengths kBase005 = wavelengths(0.05f), kBase012 = wavelengths(0.12f),
                  kBase03 = wavelengths(0.3f), kBase04 = wavelengths(0.4f),
                  kBase05 = wavelengths(0.5f), kBase2 = wavelengths(2.0f);

// fbm(x, y, seed, base, octaves, footprint) at the point rotate_octaves(x, y) with base's
// wavelengths: the same bits.
inline float fbm_at(const RotatedPoint& at, std::uint32_t seed, const Wavelengths& base,
                    int octaves, float footprint) {
  const __m128i h =
      hash32x4(_mm_add_epi32(_mm_set1_epi32(int(seed)), _mm_setr_epi32(0, 101, 202, 303)));
  const __m128i m255 = _mm_set1_epi32(255);
  return fbm_octaves({base.wl, base.inv, _mm_and_si128(h, m255),
                      _mm_and_si128(_mm_srli_epi32(h, 8), m255), octaves},
                     at, footprint);
}

}  // namespace

float fbm(float x, float y, std::uint32_t seed, float base, int octaves, float footprint) {
  if (octaves > 4) return fbm_scalar(x, y, seed, base, octaves, footprint);
  return fbm_octaves(octave_setup(seed, base, octaves), rotate_octaves(x, y), footprint);
}

NoiseLayer::NoiseLayer(std::uint32_t seed, float base, int n) : octaves(n) {
  OMNI_CHECK(n >= 1 && n <= 4) << "a noise layer has 1 to 4 octaves, not " << n;
  const OctaveSetup setup = octave_setup(seed, base, octaves);
  _mm_store_ps(wl, setup.wl);
  _mm_store_ps(inv, setup.inv);
  _mm_store_si128(reinterpret_cast<__m128i*>(sx), setup.sx);
  _mm_store_si128(reinterpret_cast<__m128i*>(sy), setup.sy);
}

OMNI_SIM_HOT V3 albedo(const Material& m, const V3& point, const V3& normal, const V3& half,
                       std::uint32_t seed, float fp) {
  const V3 p = point, n = normal;
  float u, v;
  int axis;
  plane_coords(p, n, u, v, axis);
  const std::uint32_t s = seed * 7919u + std::uint32_t(axis) * 31u;
  // Fine noise common to every material: gives stereo matching something to hold on to.
  const RotatedPoint at = rotate_octaves(u, v);  // most layers are noise at (u, v)
  const float fine = m.noise * fbm_at(at, s, kBase012, 3, fp);
  switch (m.pattern) {
    case Pattern::kPlain:
      return m.a * (1.0f + fine);
    case Pattern::kCardboard: {
      V3 c = m.a * (1.0f + fine + 0.06f * fbm_at(at, s + 5, kBase05, 2, fp));
      if (axis == 2 && n.z > 0) {
        // Tape along the flaps' seam.
        const float tape = band(p.y, 0.025f, fp);
        c = lerp(c, m.a * 1.25f + V3{0.05f, 0.05f, 0.03f}, 0.8f * tape);
      } else {
        // A label with a barcode in the upper part of one side, position from the seed.
        const float ru = (float(hash32(s) & 255) / 255.0f - 0.5f) * 0.4f;
        const float side_u = u - ru * (axis == 0 ? half.y : half.x);
        const float side_v = v - 0.45f * half.z;
        const float in = band(side_u, 0.06f, fp) * band(side_v, 0.04f, fp);
        if (in > 0) {
          const float bars = square_wave(side_u * 90.0f + float(hash32(s + 1) & 7), fp * 90.0f);
          const V3 label = V3{0.85f, 0.85f, 0.82f} * (side_v > 0.0f ? 1.0f : 0.2f + 0.8f * bars);
          c = lerp(c, label, in);
        }
      }
      return c;
    }
    case Pattern::kWood: {
      // Planks along x, 0.1-0.145 m wide with 3 cm gaps.
      const float q = (axis == 2 ? p.y : v) / 0.13f;
      const float gap = 1.0f - band(fract(q) - 0.5f, 0.38f, fp / 0.13f);
      const float grain =
          0.12f * fbm_at(rotate_octaves(u * 0.15f, q * 3.0f), s + 9, kBase005, 3, fp);
      const float plank = 0.1f * value_noise(float(ifloor(q)) * 3.1f, 0.0f, s + 3);
      V3 c = m.a * (1.0f + grain + plank + fine);
      return lerp(c, m.b, gap * (axis == 2 ? 1.0f : 0.3f));
    }
    case Pattern::kHazard: {
      const float w = m.scale;
      const float t = square_wave((u + v) / (2 * w), fp / (2 * w));
      return lerp(m.b, m.a, t) * (1.0f + fine);
    }
    case Pattern::kChecker: {
      // p in the board plane: x across, y down; squares of m.scale with a white margin.
      const float sq = m.scale;
      const float fw = fp / sq;
      const float cu = p.x / sq + m.u0, cv = p.y / sq + m.v0;
      // Filtered checker (product of two filtered square waves, mapped to +-1).
      const float a = 2 * square_wave(cu * 0.5f, fw * 0.5f) - 1,
                  b = 2 * square_wave(cv * 0.5f, fw * 0.5f) - 1;
      const float black = 0.5f + 0.5f * a * b;
      const float inside = band(p.x, half.x - sq, fp) * band(p.y, half.y - sq, fp);
      return lerp(m.a, m.b, black * inside);
    }
    case Pattern::kVest: {
      // Bands around the torso (local z of the ellipsoid) and braces over the shoulders.
      const float zz = p.z / half.z, yy = std::fabs(p.y) / half.y;
      float refl =
          std::max(band(zz + 0.45f, 0.08f, fp / half.z), band(zz - 0.05f, 0.08f, fp / half.z));
      if (zz > 0.1f) refl = std::max(refl, band(yy - 0.42f, 0.1f, fp / half.y));
      return lerp(m.a, m.b, refl) * (1.0f + 0.5f * fine);
    }
    case Pattern::kUpright: {
      // Punched slots every 5 cm up the upright's face.
      const float hole =
          (axis != 2) ? square_wave(p.z / 0.05f, fp / 0.05f) * band(u, 0.012f, fp) : 0.0f;
      return lerp(m.a * (1.0f + fine), V3{0.03f, 0.03f, 0.03f}, 0.8f * hole);
    }
    case Pattern::kMesh: {
      const float g = m.scale;
      const float wire = std::max(band(fract(u / g) - 0.5f, 0.08f, fp / g),
                                  band(fract(v / g) - 0.5f, 0.08f, fp / g));
      return lerp(m.b, m.a, wire) * (1.0f + fine);
    }
    case Pattern::kWrap: {
      // Cartons seen through film: a grid of slightly different boxes, glossy streaks.
      const float cw = m.scale;
      const float cu = u / cw, cvv = v / (0.8f * cw);
      const int iu = ifloor(cu), iv = ifloor(cvv);
      const float tone = 0.15f * lattice(iu, iv, s + 21);
      const float seam = std::max(band(fract(cu) - 0.5f, 0.47f, fp / cw), 0.0f);
      const float seam2 = band(fract(cvv) - 0.5f, 0.47f, fp / (0.8f * cw));
      const float streak =
          0.12f * fbm_at(rotate_octaves(u * 4.0f, v * 0.3f), s + 22, kBase04, 2, fp);
      const V3 c = m.a * (1.0f + tone + fine + streak);
      return lerp(m.b, c, seam * seam2);
    }
    case Pattern::kHead: {
      // Hair above the brow and behind; skin on the face (local +x) below it.
      const float face =
          clamp01((p.x / half.x - 0.15f) * 6.0f) * clamp01((0.25f - p.z / half.z) * 6.0f);
      const V3 hair = m.b * (1.0f + 2.0f * fine);
      return lerp(hair, m.a * (1.0f + fine), face);
    }
    case Pattern::kStripes: {
      const float t = square_wave(p.z / m.scale, fp / m.scale);
      return lerp(m.a, m.b, t) * (1.0f + fine);
    }
    case Pattern::kPlaid: {
      const float t1 = square_wave(p.z / m.scale, fp / m.scale);
      const float t2 = square_wave((p.x + p.y) / m.scale, fp / m.scale);
      return lerp(m.a, m.b, 0.5f * (t1 + t2)) * (1.0f + fine);
    }
    case Pattern::kRibbed: {
      const float ring =
          band(fract(p.z / (2 * half.z) * 3.0f + 0.5f) - 0.5f, 0.04f, fp / (0.67f * half.z));
      V3 c = m.a * (1.0f + fine + 0.1f * fbm_at(at, s + 2, kBase03, 2, fp));
      if (axis == 2 && n.z > 0) {  // lid: rim and bung
        const float r = std::sqrt(p.x * p.x + p.y * p.y) / half.x;
        c = c * (1.0f - 0.35f * band(r - 0.9f, 0.04f, fp / half.x) -
                 0.5f * band(std::hypot(p.x - 0.5f * half.x, p.y), 0.03f, fp));
        return c;
      }
      return lerp(c, m.a * 0.6f, ring);
    }
    case Pattern::kWall: {
      const float panel = band(fract(u / m.scale) - 0.5f, 0.49f, fp / m.scale);
      V3 c = lerp(m.a * 0.7f, m.a * (1.0f + fine + 0.08f * fbm_at(at, s, kBase2, 3, fp)), panel);
      const float lower = band(p.z + half.z - 0.6f, 0.6f, fp);
      return lerp(c, m.b * (1.0f + fine), lower);
    }
    case Pattern::kCeiling: {
      const float beam = band(fract(u / m.scale) - 0.5f, 0.45f, fp / m.scale);
      return lerp(m.b, m.a * (1.0f + fine), beam);
    }
    case Pattern::kCone: {
      const float zz = p.z / half.z;
      const float white = band(zz - 0.1f, 0.18f, fp / half.z);
      return lerp(m.a, m.b, white) * (1.0f + fine);
    }
    case Pattern::kMetal: {
      const float brushed =
          0.06f * fbm_at(rotate_octaves(u * 0.05f, v * 2.0f), s + 4, kBase03, 3, fp);
      return m.a * (1.0f + fine + brushed);
    }
  }
  return m.a;
}

FloorTexture::FloorTexture(std::uint32_t seed)
    : seed_(seed),
      stains_(seed, 6.0f, 3),
      trowel_(seed + 50, 0.6f, 3),
      aggregate_(seed + 90, 0.06f, 3),
      wear_(seed + 7, 0.3f, 3),
      paint_(seed + 8, 0.05f, 2) {}

void FloorTexture::add_lane(const Lane& l) {
  if (lanes_.size() % 4 == 0) {
    LaneBounds4 b;
    for (int i = 0; i < 4; ++i) {  // never passes: x < 1e30 - pad
      b.lo_x[i] = b.lo_y[i] = 1e30f;
      b.hi_x[i] = b.hi_y[i] = -1e30f;
      b.half_width[i] = 0;
    }
    lane_bounds_.push_back(b);
  }
  LaneBounds4& b = lane_bounds_.back();
  const std::size_t i = lanes_.size() % 4;
  b.lo_x[i] = std::min(l.x0, l.x1);
  b.hi_x[i] = std::max(l.x0, l.x1);
  b.lo_y[i] = std::min(l.y0, l.y1);
  b.hi_y[i] = std::max(l.y0, l.y1);
  b.half_width[i] = l.half_width;
  lanes_.push_back(l);
}

OMNI_SIM_HOT V3 FloorTexture::albedo(float x, float y, float fp) const {
  const float k = texture;
  const std::uint32_t seed = seed_;
  // Every layer of the floor is noise at the same point.
  const RotatedPoint at = rotate_octaves(x, y);
  auto noise = [&](const NoiseLayer& layer) { return fbm_octaves(octave_setup(layer), at, fp); };
  // Concrete: large pale/dark stains, mid-scale trowel marks, fine aggregate.
  float g = brightness * (1.0f + k * (0.14f * noise(stains_) + 0.10f * noise(trowel_) +
                                      0.12f * noise(aggregate_)));
  // Aggregate speckles: small dark and light dots on a 3 cm lattice.
  if (fp < 0.03f) {
    const float cu = x / 0.03f, cv = y / 0.03f;
    const int iu = ifloor(cu), iv = ifloor(cv);
    const std::uint32_t h =
        hash32(std::uint32_t(iu) * 73856093u ^ std::uint32_t(iv) * 19349663u ^ seed);
    if ((h & 7) == 0) {
      const float dx = fract(cu) - 0.5f, dy = fract(cv) - 0.5f;
      const float d = std::sqrt(dx * dx + dy * dy) * 0.03f;
      const float dot = band(d, 0.006f, fp) * resolve(0.012f, fp);
      g *= 1.0f + k * dot * (((h >> 3) & 1) ? 0.35f : -0.35f);
    }
  }
  // Expansion joints.
  if (joint_spacing > 0) {
    const float jx = (fract(x / joint_spacing + 0.5f) - 0.5f) * joint_spacing;
    const float jy = (fract(y / joint_spacing + 0.5f) - 0.5f) * joint_spacing;
    const float joint = std::max(band(jx, 0.006f, fp), band(jy, 0.006f, fp));
    g *= 1.0f - 0.45f * joint;
  }
  V3 c{g, g, g * 0.97f};
  const __m128 vx = _mm_set1_ps(x), vy = _mm_set1_ps(y), vfp = _mm_set1_ps(fp);
  for (std::size_t q = 0; q < lane_bounds_.size(); ++q) {
    // Four lanes' bounding tests at once (the same comparisons as one at a time), then the
    // lanes that pass in their order.
    const LaneBounds4& b = lane_bounds_[q];
    const __m128 pad = _mm_add_ps(_mm_loadu_ps(b.half_width), vfp);
    const __m128 out =
        _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(vx, _mm_sub_ps(_mm_loadu_ps(b.lo_x), pad)),
                            _mm_cmpgt_ps(vx, _mm_add_ps(_mm_loadu_ps(b.hi_x), pad))),
                  _mm_or_ps(_mm_cmplt_ps(vy, _mm_sub_ps(_mm_loadu_ps(b.lo_y), pad)),
                            _mm_cmpgt_ps(vy, _mm_add_ps(_mm_loadu_ps(b.hi_y), pad))));
    int near = ~_mm_movemask_ps(out) & 15;
    while (near) {
      const Lane& l = lanes_[4 * q + std::size_t(__builtin_ctz(unsigned(near)))];
      near &= near - 1;
      // Distance to the segment.
      const float dx = l.x1 - l.x0, dy = l.y1 - l.y0;
      const float len2 = dx * dx + dy * dy;
      const float t =
          std::clamp(((x - l.x0) * dx + (y - l.y0) * dy) / std::max(len2, 1e-6f), 0.0f, 1.0f);
      const float ex = l.x0 + t * dx - x, ey = l.y0 + t * dy - y;
      float cover = band(std::sqrt(ex * ex + ey * ey), l.half_width, fp);
      if (cover <= 0) continue;
      if (l.dashed) cover *= square_wave(t * std::sqrt(len2) / 1.6f, fp / 1.6f);
      // Worn paint: the concrete shows through in patches.
      const float wear = clamp01(0.85f + 0.5f * noise(wear_));
      c = lerp(c, l.color * (1.0f + 0.1f * noise(paint_)), cover * wear);
    }
  }
  return c;
}

}  // namespace omni::sim
