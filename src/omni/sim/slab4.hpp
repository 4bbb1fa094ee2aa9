#pragma once
// One ray against four axis-aligned boxes at once (SSE, the x86-64-v2 baseline): the BVH's wide
// nodes and the renderer's per-tile primitive lists share it.
#include <immintrin.h>

#include <cmath>

#include "omni/sim/vec.hpp"

namespace omni::sim {

// 1 / d per component, finite (+-1e30 for a zero component) so that slab products never give NaN.
inline V3 safe_inverse(V3 d) {
  auto inv = [](float v) { return std::fabs(v) > 1e-20f ? 1.0f / v : (v >= 0 ? 1e30f : -1e30f); };
  return {inv(d.x), inv(d.y), inv(d.z)};
}

struct Ray4 {
  __m128 ox, oy, oz, ix, iy, iz;
};
inline Ray4 ray4(V3 o, V3 inv) {
  return {_mm_set1_ps(o.x),   _mm_set1_ps(o.y),   _mm_set1_ps(o.z),
          _mm_set1_ps(inv.x), _mm_set1_ps(inv.y), _mm_set1_ps(inv.z)};
}

// The slab test's end: the entry and exit distances of four boxes from the slab distances of each
// axis, clipped to [tmin, tmax]; returns the bit mask of the boxes hit, writes the entries.
inline int slab4_clip(__m128 x0, __m128 x1, __m128 y0, __m128 y1, __m128 z0, __m128 z1, float tmin,
                      float tmax, float tnear[4]) {
  const __m128 t0 = _mm_max_ps(_mm_max_ps(_mm_min_ps(x0, x1), _mm_min_ps(y0, y1)),
                               _mm_max_ps(_mm_min_ps(z0, z1), _mm_set1_ps(tmin)));
  const __m128 t1 = _mm_min_ps(_mm_min_ps(_mm_max_ps(x0, x1), _mm_max_ps(y0, y1)),
                               _mm_min_ps(_mm_max_ps(z0, z1), _mm_set1_ps(tmax)));
  _mm_storeu_ps(tnear, t0);
  return _mm_movemask_ps(_mm_cmple_ps(t0, t1));
}

// Slab test of the four boxes (N has lo_x[4] ... hi_z[4]) for t in [tmin, tmax]; returns the
// bit mask of the boxes hit and writes their entry distances.
template <class N>
inline int slab4(const N& n, const Ray4& r, float tmin, float tmax, float tnear[4]) {
  auto slab = [](const float* bound, __m128 o, __m128 inv) {
    return _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(bound), o), inv);
  };
  return slab4_clip(slab(n.lo_x, r.ox, r.ix), slab(n.hi_x, r.ox, r.ix), slab(n.lo_y, r.oy, r.iy),
                    slab(n.hi_y, r.oy, r.iy), slab(n.lo_z, r.oz, r.iz), slab(n.hi_z, r.oz, r.iz),
                    tmin, tmax, tnear);
}

// The same for boxes stored relative to the ray's origin (lo - o and hi - o, worked out as slab4
// does), so the same bits without the subtractions: the tile lists serve rays from one eye.
template <class N>
inline int slab4_from_origin(const N& n, const Ray4& r, float tmin, float tmax, float tnear[4]) {
  auto slab = [](const float* bound, __m128 inv) { return _mm_mul_ps(_mm_loadu_ps(bound), inv); };
  return slab4_clip(slab(n.lo_x, r.ix), slab(n.hi_x, r.ix), slab(n.lo_y, r.iy), slab(n.hi_y, r.iy),
                    slab(n.lo_z, r.iz), slab(n.hi_z, r.iz), tmin, tmax, tnear);
}

}  // namespace omni::sim
