#pragma once
// A bounding volume hierarchy over primitives (binned SAH build: a few thousand primitives take
// about a millisecond; the scene builds its static tree once and the moving things' every frame),
// with closest-hit and any-hit traversal.
// Written here rather than taken from a library: it must be tiny, allocation-free per ray and
// work directly on our analytic primitives.
#include <cstdint>
#include <vector>

#include "omni/sim/shapes.hpp"

namespace omni::sim {

struct Hit {
  float t = 0;
  std::int32_t prim = -1;  // index into Bvh::prims(), -1 = nothing
};

class Bvh {
 public:
  // Reorders a copy of the primitives into leaf order.
  void build(std::vector<Primitive> prims);

  const std::vector<Primitive>& prims() const { return prims_; }
  bool empty() const { return prims_.empty(); }

  // Closest hit with t in (tmin, tmax). With only_object >= 0, other objects are transparent.
  Hit closest(V3 origin, V3 dir, float tmin, float tmax, std::int64_t only_object = -1) const;
  // The same on the binary tree (kept as the reference for tests).
  Hit closest_binary(V3 origin, V3 dir, float tmin, float tmax,
                     std::int64_t only_object = -1) const;
  // Whether anything is hit with t in (tmin, tmax).
  bool any(V3 origin, V3 dir, float tmin, float tmax) const;
  // Whether the box overlaps a primitive's bounds (conservative: false proves that no primitive
  // reaches into it).
  bool may_overlap(const Aabb& box) const;

 private:
  struct Node {
    V3 lo, hi;
    std::uint32_t first = 0;  // leaf: first primitive; inner: index of the second child
    std::uint32_t count = 0;  // primitives in a leaf; 0 for an inner node (first child follows)
  };
  // Traversal runs on a 4-wide tree collapsed from the binary one: four boxes tested at once with
  // SSE, half the levels.
  struct Node4 {
    float lo_x[4], lo_y[4], lo_z[4], hi_x[4], hi_y[4], hi_z[4];
    std::int32_t child[4];   // >= 0: a Node4; < 0: a leaf, ~child = its first primitive
    std::uint32_t count[4];  // a leaf's primitive count
    std::uint32_t valid;     // bit mask of the used slots
  };
  std::uint32_t build_node(std::vector<std::uint32_t>& idx, std::vector<Aabb>& boxes,
                           std::vector<V3>& centers, std::uint32_t begin, std::uint32_t end);
  std::int32_t collapse(std::uint32_t node);

  std::vector<Primitive> prims_;
  std::vector<Node> nodes_;
  std::vector<Node4> wide_;
};

}  // namespace omni::sim
