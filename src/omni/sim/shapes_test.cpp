#include "omni/sim/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "omni/sim/bvh.hpp"
#include "omni/sim/random.hpp"

namespace omni::sim {
namespace {

V3 random_unit(Random& r) {
  for (;;) {
    const V3 v{float(r.uniform(-1, 1)), float(r.uniform(-1, 1)), float(r.uniform(-1, 1))};
    if (length(v) > 0.1f && length(v) <= 1.0f) return normalize(v);
  }
}

// Implicit surface functions in the local frame (0 on the surface).
float surface_distance(const Primitive& p, V3 q) {
  const V3 h = p.half;
  switch (p.shape) {
    case Shape::kBox: {
      const V3 d = vabs(q) - h;
      return std::fmax(d.x, std::fmax(d.y, d.z));
    }
    case Shape::kEllipsoid:
      return length(q / h) - 1.0f;
    case Shape::kCylinder:
      return std::fmax(std::hypot(q.x, q.y) - h.x, std::fabs(q.z) - h.z);
    case Shape::kCapsule: {
      const float z = std::fmax(-h.z, std::fmin(h.z, q.z));
      return length(V3{q.x, q.y, q.z - z}) - h.x;
    }
    case Shape::kCone: {
      const float r = h.x + (h.y - h.x) * (q.z + h.z) / (2 * h.z);
      return std::fmax(
          (std::hypot(q.x, q.y) - r) / std::sqrt(1 + std::pow((h.y - h.x) / (2 * h.z), 2.0f)),
          std::fabs(q.z) - h.z);
    }
  }
  return 0;
}

std::vector<Primitive> random_prims(Random& r, int n) {
  std::vector<Primitive> out;
  for (int i = 0; i < n; ++i) {
    const V3 c{float(r.uniform(-5, 5)), float(r.uniform(-5, 5)), float(r.uniform(0, 3))};
    const M3 rot = local_from_world_z_axis(random_unit(r), random_unit(r));
    const float a = float(r.uniform(0.1, 0.8)), b = float(r.uniform(0.1, 0.8)),
                c2 = float(r.uniform(0.1, 0.8));
    Primitive p;
    switch (i % 6) {
      case 0:
        p = make_box(c, {a, b, c2}, rot);
        break;
      case 1:
        p = make_box(c, {a, b, c2});
        break;  // axis-aligned fast path
      case 2:
        p = make_ellipsoid(c, {a, b, c2}, rot);
        break;
      case 3:
        p = make_cylinder(c, a, b, rot);
        break;
      case 4:
        p = make_capsule(c, c + random_unit(r) * b * 2, a * 0.5f);
        break;
      default:
        p = make_cone(c, a, a * 0.3f, b, rot);
        break;
    }
    p.object = std::uint32_t(i);
    out.push_back(p);
  }
  return out;
}

TEST(Shapes, HitsLieOnTheSurfaceWithOutwardNormals) {
  Random r(7);
  const auto prims = random_prims(r, 60);
  int hits = 0;
  for (const Primitive& p : prims) {
    for (int k = 0; k < 200; ++k) {
      const V3 o = p.center + random_unit(r) * 4.0f;
      const V3 target = p.center + V3{float(r.uniform(-0.3, 0.3)), float(r.uniform(-0.3, 0.3)),
                                      float(r.uniform(-0.3, 0.3))};
      const V3 d = normalize(target - o);
      float t;
      Primitive q = p;
      q.aligned =
          q.shape == Shape::kBox && q.rot.r0.x == 1.0f && q.rot.r1.y == 1.0f && q.rot.r2.z == 1.0f;
      if (!intersect(q, o, d, 1e-4f, 1e30f, t)) continue;
      ++hits;
      const V3 local = to_local(p, o + d * t);
      EXPECT_NEAR(surface_distance(p, local), 0.0f, 5e-4f) << int(p.shape);
      const V3 n = mul_t(p.rot, local_normal(p, local));
      EXPECT_LT(dot(n, d), 1e-3f) << "the ray enters from outside";
      // Bounds contain the hit.
      const Aabb b = bounds(p);
      const V3 w = o + d * t;
      EXPECT_TRUE(w.x >= b.lo.x - 1e-3f && w.x <= b.hi.x + 1e-3f && w.z >= b.lo.z - 1e-3f &&
                  w.z <= b.hi.z + 1e-3f);
    }
  }
  EXPECT_GT(hits, 3000);
}

TEST(Bvh, ClosestAndAnyAgreeWithBruteForce) {
  Random r(11);
  const auto prims = random_prims(r, 400);
  Bvh bvh;
  bvh.build(prims);
  ASSERT_EQ(bvh.prims().size(), prims.size());
  for (int k = 0; k < 3000; ++k) {
    const V3 o{float(r.uniform(-8, 8)), float(r.uniform(-8, 8)), float(r.uniform(0, 6))};
    const V3 d = random_unit(r);
    float best = 1e30f;
    std::int64_t best_obj = -1;
    for (const Primitive& p : prims) {
      float t;
      if (intersect(p, o, d, 1e-4f, best, t)) {
        best = t;
        best_obj = p.object;
      }
    }
    const Hit h = bvh.closest(o, d, 1e-4f, 1e30f);
    ASSERT_EQ(h.prim >= 0, best_obj >= 0);
    EXPECT_EQ(bvh.any(o, d, 1e-4f, 1e30f), best_obj >= 0);
    if (best_obj < 0) continue;
    EXPECT_NEAR(h.t, best, 1e-4f);
    EXPECT_EQ(std::int64_t(bvh.prims()[std::size_t(h.prim)].object), best_obj);
    // Filtering by object sees only that object.
    const Hit only = bvh.closest(o, d, 1e-4f, 1e30f, best_obj);
    ASSERT_GE(only.prim, 0);
    EXPECT_EQ(std::int64_t(bvh.prims()[std::size_t(only.prim)].object), best_obj);
  }
}

TEST(Bvh, MayOverlapAgreesWithThePrimitivesBounds) {
  Random r(12);
  const auto prims = random_prims(r, 400);
  Bvh bvh;
  bvh.build(prims);
  int overlapping = 0;
  for (int k = 0; k < 2000; ++k) {
    const V3 c{float(r.uniform(-8, 8)), float(r.uniform(-8, 8)), float(r.uniform(0, 6))};
    const V3 h{float(r.uniform(0.01, 1)), float(r.uniform(0.01, 1)), float(r.uniform(0.01, 1))};
    const Aabb box{c - h, c + h};
    bool any = false;
    for (const Primitive& p : prims) {
      const Aabb b = bounds(p);
      any = any || (b.lo.x <= box.hi.x && b.hi.x >= box.lo.x && b.lo.y <= box.hi.y &&
                    b.hi.y >= box.lo.y && b.lo.z <= box.hi.z && b.hi.z >= box.lo.z);
    }
    EXPECT_EQ(bvh.may_overlap(box), any);
    overlapping += any;
  }
  EXPECT_GT(overlapping, 100);
  EXPECT_LT(overlapping, 1900);
}

}  // namespace
}  // namespace omni::sim
