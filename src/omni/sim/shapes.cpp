#include "omni/sim/shapes.hpp"

#include <algorithm>
#include <cmath>

namespace omni::sim {

M3 local_from_world_z_axis(V3 axis, V3 hint_x) {
  const V3 z = normalize(axis);
  V3 x = hint_x - z * dot(hint_x, z);
  if (length(x) < 1e-4f) {
    const V3 alt = std::fabs(z.x) < 0.9f ? V3{1, 0, 0} : V3{0, 1, 0};
    x = alt - z * dot(alt, z);
  }
  x = normalize(x);
  return {x, cross(z, x), z};
}

Primitive make_box(V3 center, V3 half, const M3& rot) {
  Primitive p;
  p.shape = Shape::kBox;
  p.center = center;
  p.half = half;
  p.rot = rot;
  return p;
}
Primitive make_ellipsoid(V3 center, V3 radii, const M3& rot) {
  Primitive p = make_box(center, radii, rot);
  p.shape = Shape::kEllipsoid;
  return p;
}
Primitive make_sphere(V3 center, float radius) { return make_ellipsoid(center, {radius, radius, radius}); }
Primitive make_cylinder(V3 center, float radius, float half_height, const M3& rot) {
  Primitive p = make_box(center, {radius, radius, half_height}, rot);
  p.shape = Shape::kCylinder;
  return p;
}
Primitive make_capsule(V3 a, V3 b, float radius) {
  const V3 d = b - a;
  Primitive p = make_box((a + b) * 0.5f, {radius, radius, 0.5f * length(d)},
                         local_from_world_z_axis(length(d) > 1e-6f ? d : V3{0, 0, 1}));
  p.shape = Shape::kCapsule;
  return p;
}
Primitive make_cone(V3 center, float r_bottom, float r_top, float half_height, const M3& rot) {
  Primitive p = make_box(center, {r_bottom, r_top, half_height}, rot);
  p.shape = Shape::kCone;
  return p;
}

namespace {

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

bool hit_box(V3 o, V3 d, V3 h, float tmin, float tmax, float& t) {
  float t0 = -1e30f, t1 = 1e30f;
  for (int i = 0; i < 3; ++i) {
    const float inv = 1.0f / d[i];
    float a = (-h[i] - o[i]) * inv, b = (h[i] - o[i]) * inv;
    if (std::isnan(a) || std::isnan(b)) {  // parallel ray on a slab plane
      if (std::fabs(o[i]) > h[i]) return false;
      continue;
    }
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1) return false;
  float best = tmax;
  if (!accept(t0, tmin, tmax, best)) accept(t1, tmin, tmax, best);
  if (best < tmax) {
    t = best;
    return true;
  }
  return false;
}

bool hit_ellipsoid(V3 o, V3 d, V3 r, float tmin, float tmax, float& t) {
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

bool hit_cylinder(V3 o, V3 d, float r, float h, float tmin, float tmax, float& t) {
  float best = tmax, t0, t1;
  if (roots(d.x * d.x + d.y * d.y, o.x * d.x + o.y * d.y, o.x * o.x + o.y * o.y - r * r, t0, t1)) {
    for (float c : {t0, t1}) {
      const float z = o.z + c * d.z;
      if (std::fabs(z) <= h) accept(c, tmin, tmax, best);
    }
  }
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

bool hit_capsule(V3 o, V3 d, float r, float h, float tmin, float tmax, float& t) {
  float best = tmax, t0, t1;
  if (roots(d.x * d.x + d.y * d.y, o.x * d.x + o.y * d.y, o.x * o.x + o.y * o.y - r * r, t0, t1)) {
    for (float c : {t0, t1}) {
      const float z = o.z + c * d.z;
      if (std::fabs(z) <= h) accept(c, tmin, tmax, best);
    }
  }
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

bool hit_cone(V3 o, V3 d, float r0, float r1, float h, float tmin, float tmax, float& t) {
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

}  // namespace

bool intersect(const Primitive& p, V3 origin, V3 dir, float tmin, float tmax, float& t) {
  if (p.aligned) return hit_box(origin - p.center, dir, p.half, tmin, tmax, t);
  const V3 o = mul(p.rot, origin - p.center), d = mul(p.rot, dir);
  switch (p.shape) {
    case Shape::kBox: return hit_box(o, d, p.half, tmin, tmax, t);
    case Shape::kEllipsoid: return hit_ellipsoid(o, d, p.half, tmin, tmax, t);
    case Shape::kCylinder: return hit_cylinder(o, d, p.half.x, p.half.z, tmin, tmax, t);
    case Shape::kCapsule: return hit_capsule(o, d, p.half.x, p.half.z, tmin, tmax, t);
    case Shape::kCone: return hit_cone(o, d, p.half.x, p.half.y, p.half.z, tmin, tmax, t);
  }
  return false;
}

V3 to_local(const Primitive& p, V3 world) { return mul(p.rot, world - p.center); }

V3 local_normal(const Primitive& p, V3 q) {
  const V3 h = p.half;
  switch (p.shape) {
    case Shape::kBox: {
      const float ax = std::fabs(q.x) / h.x, ay = std::fabs(q.y) / h.y, az = std::fabs(q.z) / h.z;
      if (ax >= ay && ax >= az) return {q.x > 0 ? 1.0f : -1.0f, 0, 0};
      if (ay >= az) return {0, q.y > 0 ? 1.0f : -1.0f, 0};
      return {0, 0, q.z > 0 ? 1.0f : -1.0f};
    }
    case Shape::kEllipsoid: return normalize(q / (h * h));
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

Aabb bounds(const Primitive& p) {
  V3 e;  // local half extents of a box that bounds the shape
  switch (p.shape) {
    case Shape::kBox: e = p.half; break;
    case Shape::kEllipsoid: {
      // Exact extents of a rotated ellipsoid: sqrt(sum_j (R_ji r_j)^2) per world axis i.
      const M3& r = p.rot;
      const V3 h = p.half;
      auto ext = [&](float a, float b, float c) {
        return std::sqrt(a * a * h.x * h.x + b * b * h.y * h.y + c * c * h.z * h.z);
      };
      const V3 w{ext(r.r0.x, r.r1.x, r.r2.x), ext(r.r0.y, r.r1.y, r.r2.y), ext(r.r0.z, r.r1.z, r.r2.z)};
      return {p.center - w, p.center + w};
    }
    case Shape::kCylinder:
    case Shape::kCapsule: {
      // Exact: the end points (or end discs) grown by the radius.
      const V3 axis = p.rot.r2 * p.half.z, a = p.center - axis, b = p.center + axis;
      const float r = p.half.x;
      V3 g{r, r, r};
      if (p.shape == Shape::kCylinder) {
        const V3 u = p.rot.r2;
        g = V3{std::sqrt(std::fmax(0.f, 1 - u.x * u.x)), std::sqrt(std::fmax(0.f, 1 - u.y * u.y)),
               std::sqrt(std::fmax(0.f, 1 - u.z * u.z))} * r;
      }
      return {vmin(a, b) - g, vmax(a, b) + g};
    }
    case Shape::kCone: {
      const float r = std::max(p.half.x, p.half.y);
      e = {r, r, p.half.z};
      break;
    }
  }
  // World extents of the local box: |R^T| e.
  const M3& r = p.rot;
  const V3 w{std::fabs(r.r0.x) * e.x + std::fabs(r.r1.x) * e.y + std::fabs(r.r2.x) * e.z,
             std::fabs(r.r0.y) * e.x + std::fabs(r.r1.y) * e.y + std::fabs(r.r2.y) * e.z,
             std::fabs(r.r0.z) * e.x + std::fabs(r.r1.z) * e.y + std::fabs(r.r2.z) * e.z};
  return {p.center - w, p.center + w};
}

}  // namespace omni::sim
