#include "omni/sim/bvh.hpp"

#include <algorithm>
#include <cmath>

#include "omni/sim/slab4.hpp"

namespace omni::sim {

namespace {
constexpr int kBins = 12;
constexpr std::uint32_t kLeafSize = 3;

inline bool slab(const V3& lo, const V3& hi, V3 o, V3 inv, float tmin, float tmax, float& tnear) {
  const float tx0 = (lo.x - o.x) * inv.x, tx1 = (hi.x - o.x) * inv.x;
  const float ty0 = (lo.y - o.y) * inv.y, ty1 = (hi.y - o.y) * inv.y;
  const float tz0 = (lo.z - o.z) * inv.z, tz1 = (hi.z - o.z) * inv.z;
  const float t0 = std::max(std::max(std::min(tx0, tx1), std::min(ty0, ty1)),
                            std::max(std::min(tz0, tz1), tmin));
  const float t1 = std::min(std::min(std::max(tx0, tx1), std::max(ty0, ty1)),
                            std::min(std::max(tz0, tz1), tmax));
  tnear = t0;
  return t0 <= t1;
}

}  // namespace

void Bvh::build(std::vector<Primitive> prims) {
  nodes_.clear();
  prims_.clear();
  if (prims.empty()) return;
  const auto n = static_cast<std::uint32_t>(prims.size());
  std::vector<std::uint32_t> idx(n);
  std::vector<Aabb> boxes(n);
  std::vector<V3> centers(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    idx[i] = i;
    boxes[i] = bounds(prims[i]);
    centers[i] = boxes[i].center();
  }
  nodes_.reserve(2 * n);
  build_node(idx, boxes, centers, 0, n);
  wide_.clear();
  wide_.reserve(nodes_.size() / 2 + 1);
  if (nodes_[0].count > 0) {
    // A single leaf: wrap it so traversal always starts at a Node4.
    Node4 w{};
    w.lo_x[0] = nodes_[0].lo.x, w.lo_y[0] = nodes_[0].lo.y, w.lo_z[0] = nodes_[0].lo.z;
    w.hi_x[0] = nodes_[0].hi.x, w.hi_y[0] = nodes_[0].hi.y, w.hi_z[0] = nodes_[0].hi.z;
    w.child[0] = ~std::int32_t(nodes_[0].first);
    w.count[0] = nodes_[0].count;
    w.valid = 1;
    wide_.push_back(w);
  } else {
    collapse(0);
  }
  prims_.reserve(n);
  for (std::uint32_t i : idx) {
    Primitive p = prims[i];
    const M3& r = p.rot;
    p.aligned = p.shape == Shape::kBox && r.r0.x == 1.0f && r.r1.y == 1.0f && r.r2.z == 1.0f;
    prims_.push_back(p);
  }
}

std::uint32_t Bvh::build_node(std::vector<std::uint32_t>& idx, std::vector<Aabb>& boxes,
                              std::vector<V3>& centers, std::uint32_t begin, std::uint32_t end) {
  const auto me = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back({});
  Aabb box, cbox;
  for (std::uint32_t i = begin; i < end; ++i) {
    box.grow(boxes[idx[i]]);
    cbox.grow(centers[idx[i]]);
  }
  nodes_[me].lo = box.lo;
  nodes_[me].hi = box.hi;
  const std::uint32_t count = end - begin;
  auto make_leaf = [&] {
    nodes_[me].first = begin;
    nodes_[me].count = count;
    return me;
  };
  if (count <= kLeafSize) return make_leaf();

  // Binned SAH over the three axes.
  float best_cost = 1e30f;
  int best_axis = -1, best_split = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const float lo = cbox.lo[axis], hi = cbox.hi[axis];
    if (hi - lo < 1e-6f) continue;
    Aabb bin_box[kBins];
    int bin_count[kBins] = {};
    const float scale = kBins / (hi - lo);
    for (std::uint32_t i = begin; i < end; ++i) {
      const int b = std::min(kBins - 1, int((centers[idx[i]][axis] - lo) * scale));
      bin_box[b].grow(boxes[idx[i]]);
      ++bin_count[b];
    }
    float right_area[kBins];
    int right_count[kBins];
    Aabb acc;
    int cnt = 0;
    for (int b = kBins - 1; b > 0; --b) {
      acc.grow(bin_box[b]);
      cnt += bin_count[b];
      right_area[b] = acc.area();
      right_count[b] = cnt;
    }
    acc = Aabb();
    cnt = 0;
    for (int b = 0; b < kBins - 1; ++b) {
      acc.grow(bin_box[b]);
      cnt += bin_count[b];
      if (cnt == 0 || right_count[b + 1] == 0) continue;
      const float cost = acc.area() * cnt + right_area[b + 1] * right_count[b + 1];
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_split = b;
      }
    }
  }
  std::uint32_t mid;
  if (best_axis < 0) {
    if (count <= 8) return make_leaf();  // coincident centres
    mid = begin + count / 2;
  } else {
    const float lo = cbox.lo[best_axis], scale = kBins / (cbox.hi[best_axis] - lo);
    auto* split = std::partition(idx.data() + begin, idx.data() + end, [&](std::uint32_t i) {
      return std::min(kBins - 1, int((centers[i][best_axis] - lo) * scale)) <= best_split;
    });
    mid = static_cast<std::uint32_t>(split - idx.data());
    if (mid == begin || mid == end) mid = begin + count / 2;
  }
  build_node(idx, boxes, centers, begin, mid);
  const std::uint32_t right = build_node(idx, boxes, centers, mid, end);
  nodes_[me].first = right;
  nodes_[me].count = 0;
  return me;
}

std::int32_t Bvh::collapse(std::uint32_t node) {
  // Open the largest inner child until there are four.
  std::uint32_t kids[4] = {node + 1, nodes_[node].first, 0, 0};
  int n = 2;
  while (n < 4) {
    int best = -1;
    float best_area = -1;
    for (int i = 0; i < n; ++i) {
      const Node& c = nodes_[kids[i]];
      if (c.count > 0) continue;
      const float area = Aabb{c.lo, c.hi}.area();
      if (area > best_area) {
        best_area = area;
        best = i;
      }
    }
    if (best < 0) break;
    const std::uint32_t open = kids[best];
    kids[best] = open + 1;
    kids[n++] = nodes_[open].first;
  }
  const auto me = std::int32_t(wide_.size());
  wide_.push_back({});
  Node4 w{};
  for (int i = 0; i < n; ++i) {
    const Node& c = nodes_[kids[i]];
    w.lo_x[i] = c.lo.x, w.lo_y[i] = c.lo.y, w.lo_z[i] = c.lo.z;
    w.hi_x[i] = c.hi.x, w.hi_y[i] = c.hi.y, w.hi_z[i] = c.hi.z;
    if (c.count > 0) {
      w.child[i] = ~std::int32_t(c.first);
      w.count[i] = c.count;
    } else {
      w.child[i] = collapse(kids[i]);
      w.count[i] = 0;
    }
    w.valid |= 1u << i;
  }
  wide_[std::size_t(me)] = w;
  return me;
}

OMNI_SIM_HOT Hit Bvh::closest(V3 o, V3 d, float tmin, float tmax, std::int64_t only_object) const {
  Hit hit;
  if (wide_.empty()) return hit;
  const Ray4 r = ray4(o, inverse(d).safe);
  std::int32_t stack[256];
  float stack_t[256];
  int sp = 0;
  stack[sp] = 0;
  stack_t[sp++] = tmin;
  float best = tmax;
  while (sp > 0) {
    --sp;
    if (stack_t[sp] > best) continue;
    const Node4& n = wide_[std::size_t(stack[sp])];
    float tn[4];
    int mask = slab4(n, r, tmin, best, tn) & int(n.valid);
    // Leaves now; inner children pushed farthest first so the nearest comes off next.
    int order[4], k = 0;
    while (mask) {
      const int i = __builtin_ctz(unsigned(mask));
      mask &= mask - 1;
      if (n.child[i] < 0) {
        const std::uint32_t first = std::uint32_t(~n.child[i]);
        for (std::uint32_t j = first; j < first + n.count[i]; ++j) {
          const Primitive& p = prims_[j];
          if (only_object >= 0 && p.object != only_object) continue;
          float t;
          if (intersect(p, o, d, tmin, best, t)) {
            best = t;
            hit.prim = static_cast<std::int32_t>(j);
          }
        }
      } else {
        int m = k++;
        while (m > 0 && tn[order[m - 1]] < tn[i]) {
          order[m] = order[m - 1];
          --m;
        }
        order[m] = i;
      }
    }
    for (int m = 0; m < k; ++m) {
      if (tn[order[m]] > best) continue;
      stack[sp] = n.child[order[m]];
      stack_t[sp++] = tn[order[m]];
    }
  }
  hit.t = best;
  return hit;
}

Hit Bvh::closest_binary(V3 o, V3 d, float tmin, float tmax, std::int64_t only_object) const {
  Hit hit;
  if (nodes_.empty()) return hit;
  const V3 inv = safe_inverse(d);
  std::uint32_t stack[128];
  float stack_t[128];
  int sp = 0;
  std::uint32_t node = 0;
  float best = tmax;
  for (;;) {
    const Node& n = nodes_[node];
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
        const Primitive& p = prims_[i];
        if (only_object >= 0 && p.object != only_object) continue;
        float t;
        if (intersect(p, o, d, tmin, best, t)) {
          best = t;
          hit.prim = static_cast<std::int32_t>(i);
        }
      }
    } else {
      const std::uint32_t a = node + 1, b = n.first;
      float ta, tb;
      const bool ha = slab(nodes_[a].lo, nodes_[a].hi, o, inv, tmin, best, ta);
      const bool hb = slab(nodes_[b].lo, nodes_[b].hi, o, inv, tmin, best, tb);
      if (ha && hb) {
        if (ta <= tb) {
          stack_t[sp] = tb;
          stack[sp++] = b;
          node = a;
        } else {
          stack_t[sp] = ta;
          stack[sp++] = a;
          node = b;
        }
        continue;
      }
      if (ha) {
        node = a;
        continue;
      }
      if (hb) {
        node = b;
        continue;
      }
    }
    // Far children pushed earlier may lie beyond a hit found since.
    while (sp > 0 && stack_t[sp - 1] > best) --sp;
    if (sp == 0) break;
    node = stack[--sp];
  }
  hit.t = best;
  return hit;
}

OMNI_SIM_HOT bool Bvh::any(V3 o, V3 d, float tmin, float tmax) const {
  if (wide_.empty()) return false;
  const Ray4 r = ray4(o, inverse(d).safe);
  std::int32_t stack[256];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node4& n = wide_[std::size_t(stack[--sp])];
    float tn[4];
    int mask = slab4(n, r, tmin, tmax, tn) & int(n.valid);
    while (mask) {
      const int i = __builtin_ctz(unsigned(mask));
      mask &= mask - 1;
      if (n.child[i] < 0) {
        const std::uint32_t first = std::uint32_t(~n.child[i]);
        for (std::uint32_t j = first; j < first + n.count[i]; ++j) {
          float t;
          if (intersect(prims_[j], o, d, tmin, tmax, t)) return true;
        }
      } else {
        stack[sp++] = n.child[i];
      }
    }
  }
  return false;
}

bool Bvh::may_overlap(const Aabb& box) const {
  if (wide_.empty()) return false;
  std::int32_t stack[256];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node4& n = wide_[std::size_t(stack[--sp])];
    for (int i = 0; i < 4; ++i) {
      if (!(n.valid >> i & 1u) || n.lo_x[i] > box.hi.x || n.hi_x[i] < box.lo.x ||
          n.lo_y[i] > box.hi.y || n.hi_y[i] < box.lo.y || n.lo_z[i] > box.hi.z ||
          n.hi_z[i] < box.lo.z)
        continue;
      if (n.child[i] >= 0) {
        stack[sp++] = n.child[i];
        continue;
      }
      // A leaf can group far-apart primitives (the walls): their own bounds.
      const std::uint32_t first = std::uint32_t(~n.child[i]);
      for (std::uint32_t j = first; j < first + n.count[i]; ++j) {
        const Aabb b = bounds(prims_[j]);
        if (b.lo.x <= box.hi.x && b.hi.x >= box.lo.x && b.lo.y <= box.hi.y &&
            b.hi.y >= box.lo.y && b.lo.z <= box.hi.z && b.hi.z >= box.lo.z)
          return true;
      }
    }
  }
  return false;
}

}  // namespace omni::sim
