#pragma once
// Small float vector/matrix types for the ray caster's hot loops. Eigen is used everywhere else;
// here a plain aggregate keeps the per-ray code explicit, allocation-free and easy to vectorise.
#include <cmath>
#include <cstdint>

// The ray caster's hottest functions are built twice, for the x86-64-v2 baseline and for AVX2,
// and the loader picks the AVX2 build where the CPU has it: its three-operand encodings need none
// of SSE's register copies (a tenth of the tracer's instructions). AVX2 brings no FMA, so both
// builds compute the same bits.
#define OMNI_SIM_HOT [[gnu::target_clones("avx2", "default")]]

namespace omni::sim {

struct V3 {
  float x = 0, y = 0, z = 0;
  float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};

inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
inline V3 operator*(V3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline V3 operator*(float s, V3 a) { return {a.x * s, a.y * s, a.z * s}; }
inline V3 operator*(V3 a, V3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline V3 operator/(V3 a, V3 b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }
inline float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float length(V3 a) { return std::sqrt(dot(a, a)); }
inline V3 normalize(V3 a) {
  const float l = length(a);
  return l > 0 ? a * (1.0f / l) : V3{0, 0, 1};
}
inline V3 vmin(V3 a, V3 b) {
  return {std::fmin(a.x, b.x), std::fmin(a.y, b.y), std::fmin(a.z, b.z)};
}
inline V3 vmax(V3 a, V3 b) {
  return {std::fmax(a.x, b.x), std::fmax(a.y, b.y), std::fmax(a.z, b.z)};
}
inline V3 vabs(V3 a) { return {std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)}; }
inline V3 lerp(V3 a, V3 b, float t) { return a + (b - a) * t; }

// Rows are the local axes expressed in world coordinates: local = m * world (a rotation).
struct M3 {
  V3 r0{1, 0, 0}, r1{0, 1, 0}, r2{0, 0, 1};
};
inline V3 mul(const M3& m, V3 v) { return {dot(m.r0, v), dot(m.r1, v), dot(m.r2, v)}; }
// The transpose applied: world = m^T * local.
inline V3 mul_t(const M3& m, V3 v) { return m.r0 * v.x + m.r1 * v.y + m.r2 * v.z; }
inline M3 transpose(const M3& m) {
  return {{m.r0.x, m.r1.x, m.r2.x}, {m.r0.y, m.r1.y, m.r2.y}, {m.r0.z, m.r1.z, m.r2.z}};
}
inline M3 mul(const M3& a, const M3& b) {  // a * b
  const M3 bt = transpose(b);
  return {{dot(a.r0, bt.r0), dot(a.r0, bt.r1), dot(a.r0, bt.r2)},
          {dot(a.r1, bt.r0), dot(a.r1, bt.r1), dot(a.r1, bt.r2)},
          {dot(a.r2, bt.r0), dot(a.r2, bt.r1), dot(a.r2, bt.r2)}};
}
// Rotation about z by yaw (world_from_local), returned as local_from_world rows.
inline M3 local_from_world_yaw(float yaw) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  return {{c, s, 0}, {-s, c, 0}, {0, 0, 1}};
}
// A local frame whose z axis is `axis` (unit) in the world; x is chosen perpendicular.
M3 local_from_world_z_axis(V3 axis, V3 hint_x = {1, 0, 0});

struct Aabb {
  V3 lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
  void grow(V3 p) {
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  void grow(const Aabb& b) {
    lo = vmin(lo, b.lo);
    hi = vmax(hi, b.hi);
  }
  V3 center() const { return (lo + hi) * 0.5f; }
  float area() const {
    const V3 e = hi - lo;
    return e.x < 0 ? 0.0f : 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
  }
  bool valid() const { return lo.x <= hi.x; }
};

}  // namespace omni::sim
