#pragma once
// Analytic primitives for the ray caster: boxes, ellipsoids (and spheres), cylinders, capsules and
// truncated cones, each in its own local frame so that textures stick to the moving object.
#include <cstdint>

#include "omni/sim/vec.hpp"

namespace omni::sim {

enum class Shape : std::uint8_t { kBox, kEllipsoid, kCylinder, kCapsule, kCone };

struct Primitive {
  M3 rot;       // local_from_world rotation (rows: local axes in the world)
  V3 center;    // world position of the local origin
  // Shape parameters in the local frame:
  //   box: half extents; ellipsoid: radii; cylinder: (radius, radius, half height) along z;
  //   capsule: (radius, radius, half segment length) along z; cone: (r at -z, r at +z, half height).
  V3 half;
  Shape shape = Shape::kBox;
  std::uint8_t aligned = 0;   // rot is the identity: intersect skips the transform (set by Bvh)
  std::uint16_t material = 0;
  std::uint32_t object = 0;   // index into the scene's objects
  std::uint32_t seed = 0;     // texture variation
  float shadow = -1;          // baked static shadow from the brightest lamp, [0, 1]; -1 = cast rays
};

// Builders (world pose given as local_from_world rotation and centre).
Primitive make_box(V3 center, V3 half, const M3& rot = {});
Primitive make_ellipsoid(V3 center, V3 radii, const M3& rot = {});
Primitive make_sphere(V3 center, float radius);
Primitive make_cylinder(V3 center, float radius, float half_height, const M3& rot = {});
// A capsule between two world points.
Primitive make_capsule(V3 a, V3 b, float radius);
Primitive make_cone(V3 center, float r_bottom, float r_top, float half_height, const M3& rot = {});

// First intersection with t in (tmin, tmax); writes t. Ray direction need not be unit (t is in
// units of the direction's length).
bool intersect(const Primitive& p, V3 origin, V3 dir, float tmin, float tmax, float& t);
// Local-frame point and unit normal at a world point on the surface.
V3 to_local(const Primitive& p, V3 world);
V3 local_normal(const Primitive& p, V3 local_point);
// World bounds.
Aabb bounds(const Primitive& p);

}  // namespace omni::sim
