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
Primitive make_sphere(V3 center, float radius) {
  return make_ellipsoid(center, {radius, radius, radius});
}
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

Aabb bounds(const Primitive& p) {
  V3 e;  // local half extents of a box that bounds the shape
  switch (p.shape) {
    case Shape::kBox:
      e = p.half;
      break;
    case Shape::kEllipsoid: {
      // Exact extents of a rotated ellipsoid: sqrt(sum_j (R_ji r_j)^2) per world axis i.
      const M3& r = p.rot;
      const V3 h = p.half;
      auto ext = [&](float a, float b, float c) {
        return std::sqrt(a * a * h.x * h.x + b * b * h.y * h.y + c * c * h.z * h.z);
      };
      const V3 w{ext(r.r0.x, r.r1.x, r.r2.x), ext(r.r0.y, r.r1.y, r.r2.y),
                 ext(r.r0.z, r.r1.z, r.r2.z)};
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
               std::sqrt(std::fmax(0.f, 1 - u.z * u.z))} *
            r;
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
