#pragma once
// Analytic primitives for the ray caster: boxes, ellipsoids (and spheres), cylinders, capsules and
// truncated cones, each in its own local frame so that textures stick to the moving object.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "omni/sim/vec.hpp"

namespace omni::sim {

enum class Shape : std::uint8_t { kBox, kEllipsoid, kCylinder, kCapsule, kCone };

struct Primitive {
  M3 rot;     // local_from_world rotation (rows: local axes in the world)
  V3 center;  // world position of the local origin
  // Shape parameters in the local frame:
  //   box: half extents; ellipsoid: radii; cylinder: (radius, radius, half height) along z;
  //   capsule: (radius, radius, half segment length) along z; cone: (r at -z, r at +z, half
  //   height).
  V3 half;
  Shape shape = Shape::kBox;
  std::uint8_t aligned = 0;  // rot is the identity: intersect skips the transform (set by Bvh)
  std::uint16_t material = 0;
  std::uint32_t object = 0;  // index into the scene's objects
  std::uint32_t seed = 0;    // texture variation
  float shadow = -1;         // baked static shadow from the brightest lamp, [0, 1]; -1 = cast rays
};

// Builders (world pose given as local_from_world rotation and centre).
Primitive make_box(V3 center, V3 half, const M3& rot = {});
Primitive make_ellipsoid(V3 center, V3 radii, const M3& rot = {});
Primitive make_sphere(V3 center, float radius);
Primitive make_cylinder(V3 center, float radius, float half_height, const M3& rot = {});
// A capsule between two world points.
Primitive make_capsule(V3 a, V3 b, float radius);
Primitive make_cone(V3 center, float r_bottom, float r_top, float half_height, const M3& rot = {});

// Local-frame point and unit normal at a world point on the surface.
inline V3 to_local(const Primitive& p, V3 world) { return mul(p.rot, world - p.center); }
// The face of a box (half extents h) that local point q lies on: 2 axis + 1 on the positive side.
inline std::uint32_t box_face(V3 q, V3 h) {
  const float ax = std::fabs(q.x) / h.x, ay = std::fabs(q.y) / h.y, az = std::fabs(q.z) / h.z;
  if (ax >= ay && ax >= az) return q.x > 0 ? 1 : 0;
  if (ay >= az) return q.y > 0 ? 3 : 2;
  return q.z > 0 ? 5 : 4;
}
inline V3 box_face_normal(std::uint32_t face) {
  const float s = face & 1 ? 1.0f : -1.0f;
  return {face < 2 ? s : 0.0f, face / 2 == 1 ? s : 0.0f, face > 3 ? s : 0.0f};
}
// Inline: every hit asks.
inline V3 local_normal(const Primitive& p, V3 q) {
  const V3 h = p.half;
  switch (p.shape) {
    case Shape::kBox:
      return box_face_normal(box_face(q, h));
    case Shape::kEllipsoid:
      return normalize(q / (h * h));
    case Shape::kCylinder: {
      const float rr = std::sqrt(q.x * q.x + q.y * q.y) / h.x, zz = std::fabs(q.z) / h.z;
      if (zz > rr && zz > 0.999f) return {0, 0, q.z > 0 ? 1.0f : -1.0f};
      return normalize(V3{q.x, q.y, 0});
    }
    case Shape::kCapsule: {
      const float zc = std::clamp(q.z, -h.z, h.z);
      return normalize(V3{q.x, q.y, q.z - zc});
    }
    case Shape::kCone: {
      const float k = (h.y - h.x) / (2 * h.z);
      if (std::fabs(q.z) > h.z * 0.999f) {
        const float rc = q.z > 0 ? h.y : h.x;
        if (q.x * q.x + q.y * q.y < rc * rc * 0.98f) return {0, 0, q.z > 0 ? 1.0f : -1.0f};
      }
      const V3 radial = normalize(V3{q.x, q.y, 0});
      return normalize(V3{radial.x, radial.y, -k});
    }
  }
  return {0, 0, 1};
}
// World bounds.
Aabb bounds(const Primitive& p);

// First intersection with t in (tmin, tmax); writes t. Ray direction need not be unit (t is in
// units of the direction's length).
namespace shape_detail {

inline bool accept(float t, float tmin, float tmax, float& best) {
  if (t > tmin && t < best && t < tmax) {
    best = t;
    return true;
  }
  return false;
}

// Roots of a t^2 + 2 b t + c = 0 (b is the half coefficient).
inline bool roots(float a, float b, float c, float& t0, float& t1) {
  if (std::fabs(a) < 1e-12f) return false;
  const float disc = b * b - a * c;
  if (disc < 0) return false;
  const float s = std::sqrt(disc);
  t0 = (-b - s) / a;
  t1 = (-b + s) / a;
  if (t0 > t1) std::swap(t0, t1);
  return true;
}

// hit_box from the slabs' offsets from the origin (lo = -h - o, hi = h - o) and the direction's
// reciprocals (1 / d): the same bits, for many rays from one origin.
inline bool hit_box_slabs(V3 lo, V3 hi, V3 inv, float tmin, float tmax, float& t) {
  const float x0 = lo.x * inv.x, x1 = hi.x * inv.x;
  const float y0 = lo.y * inv.y, y1 = hi.y * inv.y;
  const float z0 = lo.z * inv.z, z1 = hi.z * inv.z;
  const float t0 = std::max(std::max(std::min(x0, x1), std::min(y0, y1)), std::min(z0, z1));
  const float t1 = std::min(std::min(std::max(x0, x1), std::max(y0, y1)), std::max(z0, z1));
  if (!(t0 <= t1)) return false;
  if (t0 > tmin && t0 < tmax) {
    t = t0;
    return true;
  }
  if (t1 > tmin && t1 < tmax) {
    t = t1;
    return true;
  }
  return false;
}

// The slabs' offsets hit_box_slabs takes, of a box of half extents h from origin o (box frame).
inline void box_slab_offsets(V3 o, V3 h, V3& lo, V3& hi) {
  lo = {-h.x - o.x, -h.y - o.y, -h.z - o.z};
  hi = {h.x - o.x, h.y - o.y, h.z - o.z};
}

inline bool hit_box(V3 o, V3 d, V3 h, float tmin, float tmax, float& t) {
  // A ray parallel to a slab gets +-inf there; one exactly on a slab plane (NaN) misses.
  V3 lo, hi;
  box_slab_offsets(o, h, lo, hi);
  return hit_box_slabs(lo, hi, {1.0f / d.x, 1.0f / d.y, 1.0f / d.z}, tmin, tmax, t);
}

inline bool hit_ellipsoid(V3 o, V3 d, V3 r, float tmin, float tmax, float& t) {
  const V3 inv{1.0f / r.x, 1.0f / r.y, 1.0f / r.z};
  const V3 os = o * inv, ds = d * inv;
  float t0, t1;
  if (!roots(dot(ds, ds), dot(os, ds), dot(os, os) - 1.0f, t0, t1)) return false;
  float best = tmax;
  if (!accept(t0, tmin, tmax, best)) accept(t1, tmin, tmax, best);
  if (best < tmax) {
    t = best;
    return true;
  }
  return false;
}

// The side wall |z| <= h of the unit-axis cylinder of radius r (cylinders and capsules).
inline void hit_side_wall(V3 o, V3 d, float r, float h, float tmin, float tmax, float& best) {
  float t0, t1;
  if (roots(d.x * d.x + d.y * d.y, o.x * d.x + o.y * d.y, o.x * o.x + o.y * o.y - r * r, t0, t1)) {
    for (float c : {t0, t1}) {
      const float z = o.z + c * d.z;
      if (std::fabs(z) <= h) accept(c, tmin, tmax, best);
    }
  }
}

inline bool hit_cylinder(V3 o, V3 d, float r, float h, float tmin, float tmax, float& t) {
  float best = tmax;
  hit_side_wall(o, d, r, h, tmin, tmax, best);
  if (std::fabs(d.z) > 1e-12f) {
    for (float zc : {-h, h}) {
      const float c = (zc - o.z) / d.z;
      const float x = o.x + c * d.x, y = o.y + c * d.y;
      if (x * x + y * y <= r * r) accept(c, tmin, tmax, best);
    }
  }
  if (best < tmax) {
    t = best;
    return true;
  }
  return false;
}

inline bool hit_capsule(V3 o, V3 d, float r, float h, float tmin, float tmax, float& t) {
  float best = tmax, t0, t1;
  hit_side_wall(o, d, r, h, tmin, tmax, best);
  for (float zc : {-h, h}) {
    const V3 oc{o.x, o.y, o.z - zc};
    if (roots(dot(d, d), dot(oc, d), dot(oc, oc) - r * r, t0, t1)) {
      accept(t0, tmin, tmax, best) || accept(t1, tmin, tmax, best);
    }
  }
  if (best < tmax) {
    t = best;
    return true;
  }
  return false;
}

inline bool hit_cone(V3 o, V3 d, float r0, float r1, float h, float tmin, float tmax, float& t) {
  float best = tmax, t0, t1;
  const float k = (r1 - r0) / (2 * h), a0 = 0.5f * (r0 + r1);
  const float ro = a0 + k * o.z;  // radius at the origin's height
  if (roots(d.x * d.x + d.y * d.y - k * k * d.z * d.z, o.x * d.x + o.y * d.y - k * d.z * ro,
            o.x * o.x + o.y * o.y - ro * ro, t0, t1)) {
    for (float c : {t0, t1}) {
      const float z = o.z + c * d.z;
      if (std::fabs(z) <= h && a0 + k * z >= 0) accept(c, tmin, tmax, best);
    }
  }
  if (std::fabs(d.z) > 1e-12f) {
    for (int s = 0; s < 2; ++s) {
      const float zc = s ? h : -h, rc = s ? r1 : r0;
      const float c = (zc - o.z) / d.z;
      const float x = o.x + c * d.x, y = o.y + c * d.y;
      if (x * x + y * y <= rc * rc) accept(c, tmin, tmax, best);
    }
  }
  if (best < tmax) {
    t = best;
    return true;
  }
  return false;
}

}  // namespace shape_detail

// Always inline: the BVH calls this for every candidate primitive, and GCC would not inline it
// into the callers built for AVX2 too (OMNI_SIM_HOT) by itself.
[[gnu::always_inline]] inline bool intersect(const Primitive& p, V3 origin, V3 dir, float tmin,
                                             float tmax, float& t) {
  using namespace shape_detail;
  if (p.aligned) return hit_box(origin - p.center, dir, p.half, tmin, tmax, t);
  const V3 o = mul(p.rot, origin - p.center), d = mul(p.rot, dir);
  switch (p.shape) {
    case Shape::kBox:
      return hit_box(o, d, p.half, tmin, tmax, t);
    case Shape::kEllipsoid:
      return hit_ellipsoid(o, d, p.half, tmin, tmax, t);
    case Shape::kCylinder:
      return hit_cylinder(o, d, p.half.x, p.half.z, tmin, tmax, t);
    case Shape::kCapsule:
      return hit_capsule(o, d, p.half.x, p.half.z, tmin, tmax, t);
    case Shape::kCone:
      return hit_cone(o, d, p.half.x, p.half.y, p.half.z, tmin, tmax, t);
  }
  return false;
}

}  // namespace omni::sim
