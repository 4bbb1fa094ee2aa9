#pragma once
// One ray against four axis-aligned boxes at once (SSE, the x86-64-v2 baseline): the BVH's wide
// nodes and the renderer's per-tile primitive lists share it.
#include <immintrin.h>

#include "omni/sim/vec.hpp"

namespace omni::sim {

// 1 / d per component in lanes 0-2 (lane 3: 1), the scalar division's bits; and the same made
// finite, +-1e30 where |d| <= 1e-20 (+ where d >= 0), so that slab products never give NaN: one
// division and two blends for both (the list search needs both).
struct Inverse {
  __m128 plain, safe;
};
inline Inverse inverse(V3 d) {
  const __m128 v = _mm_setr_ps(d.x, d.y, d.z, 1.0f);
  const __m128 plain = _mm_div_ps(_mm_set1_ps(1.0f), v);
  const __m128 huge = _mm_blendv_ps(_mm_set1_ps(-1e30f), _mm_set1_ps(1e30f),
                                    _mm_cmpge_ps(v, _mm_setzero_ps()));
  const __m128 abs = _mm_andnot_ps(_mm_set1_ps(-0.0f), v);
  return {plain, _mm_blendv_ps(huge, plain, _mm_cmpgt_ps(abs, _mm_set1_ps(1e-20f)))};
}
inline V3 lanes3(__m128 v) {
  alignas(16) float f[4];
  _mm_store_ps(f, v);
  return {f[0], f[1], f[2]};
}
inline V3 safe_inverse(V3 d) { return lanes3(inverse(d).safe); }

struct Ray4 {
  __m128 ox, oy, oz, ix, iy, iz;
};
// The ray from o with the (safe) inverse direction inv's lanes 0-2.
inline Ray4 ray4(V3 o, __m128 inv) {
  return {_mm_set1_ps(o.x),
          _mm_set1_ps(o.y),
          _mm_set1_ps(o.z),
          _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(0, 0, 0, 0)),
          _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(1, 1, 1, 1)),
          _mm_shuffle_ps(inv, inv, _MM_SHUFFLE(2, 2, 2, 2))};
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
// does), so the same bits without the subtractions: the tile lists serve rays from one eye. No
// tmin: a box behind the origin may pass (entry < 0), and the exact test then rejects it; the
// lists hold few such boxes, so the clip costs more than it saves.
template <class N>
inline int slab4_from_origin(const N& n, const Ray4& r, float tmax, float tnear[4]) {
  auto slab = [](const float* bound, __m128 inv) { return _mm_mul_ps(_mm_loadu_ps(bound), inv); };
  const __m128 x0 = slab(n.lo_x, r.ix), x1 = slab(n.hi_x, r.ix);
  const __m128 y0 = slab(n.lo_y, r.iy), y1 = slab(n.hi_y, r.iy);
  const __m128 z0 = slab(n.lo_z, r.iz), z1 = slab(n.hi_z, r.iz);
  const __m128 t0 =
      _mm_max_ps(_mm_max_ps(_mm_min_ps(x0, x1), _mm_min_ps(y0, y1)), _mm_min_ps(z0, z1));
  const __m128 t1 = _mm_min_ps(_mm_min_ps(_mm_max_ps(x0, x1), _mm_max_ps(y0, y1)),
                               _mm_min_ps(_mm_max_ps(z0, z1), _mm_set1_ps(tmax)));
  _mm_storeu_ps(tnear, t0);
  return _mm_movemask_ps(_mm_cmple_ps(t0, t1));
}

}  // namespace omni::sim
