#include "omni/sim/renderer.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "omni/camera/batch.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/sim/random.hpp"
#include "omni/sim/slab4.hpp"

namespace omni::sim {

namespace {

// Scales scene light to the sensor's range: mid-gray concrete under a lamp is about 150 of 255.
constexpr float kExposureScale = 0.28f;
constexpr float kEps = 1e-4f;

V3 v3(const Eigen::Vector3d& v) { return {float(v.x()), float(v.y()), float(v.z())}; }
M3 world_from_camera_m3(const Rigid3& world_from_camera) {
  // Rows of the world_from_camera rotation: world = R * camera.
  const Eigen::Matrix3d& r = world_from_camera.rotation();
  return {{float(r(0, 0)), float(r(0, 1)), float(r(0, 2))},
          {float(r(1, 0)), float(r(1, 1)), float(r(1, 2))},
          {float(r(2, 0)), float(r(2, 1)), float(r(2, 2))}};
}
inline V3 ray_at(const cv::Mat& rays, int y, int x) {
  const cv::Vec3f& r = rays.at<cv::Vec3f>(y, x);
  return {r[0], r[1], r[2]};
}

// A standard-normal-like value from a counter (sum of four uniforms): cheap, stateless, and the
// same whatever the thread that computes it.
inline float pixel_noise(std::uint64_t seed, std::uint32_t index) {
  const std::uint64_t h = mix64(seed ^ (std::uint64_t(index) * 0x9e3779b97f4a7c15ull));
  const float s = float(h & 0xffff) + float((h >> 16) & 0xffff) + float((h >> 32) & 0xffff) +
                  float((h >> 48) & 0xffff);
  return (s * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
}

// Low 64 bits of the products of two pairs of 64-bit lanes (SSE has no 64-bit multiply).
inline __m128i mul64(__m128i a, __m128i b) {
  const __m128i cross = _mm_add_epi64(_mm_mul_epu32(_mm_srli_epi64(a, 32), b),
                                      _mm_mul_epu32(a, _mm_srli_epi64(b, 32)));
  return _mm_add_epi64(_mm_mul_epu32(a, b), _mm_slli_epi64(cross, 32));
}
// mix64 of two 64-bit lanes.
inline __m128i mix64x2(__m128i x) {
  x = _mm_add_epi64(x, _mm_set1_epi64x(std::int64_t(0x9e3779b97f4a7c15ull)));
  x = mul64(_mm_xor_si128(x, _mm_srli_epi64(x, 30)),
            _mm_set1_epi64x(std::int64_t(0xbf58476d1ce4e5b9ull)));
  x = mul64(_mm_xor_si128(x, _mm_srli_epi64(x, 27)),
            _mm_set1_epi64x(std::int64_t(0x94d049bb133111ebull)));
  return _mm_xor_si128(x, _mm_srli_epi64(x, 31));
}
// pixel_noise of pixels index .. index + 3, the same bits: the four 16-bit parts of a hash are
// summed as integers (exact, as the float sum of such small integers is).
inline __m128 pixel_noise4(std::uint64_t seed, std::uint32_t index) {
  const __m128i s = _mm_set1_epi64x(std::int64_t(seed));
  auto hash2 = [&](std::uint32_t i) {
    // index * golden of pixels i and i + 1: one scalar multiply (mod 2^64, the same bits; i + 1
    // never wraps, an image has far fewer than 2^32 values).
    const std::uint64_t g = std::uint64_t(i) * 0x9e3779b97f4a7c15ull;
    const __m128i idx_golden = _mm_add_epi64(_mm_set1_epi64x(std::int64_t(g)),
                                             _mm_set_epi64x(std::int64_t(0x9e3779b97f4a7c15ull), 0));
    const __m128i h = mix64x2(_mm_xor_si128(s, idx_golden));
    // Per 32-bit half: its two 16-bit parts added.
    return _mm_add_epi32(_mm_and_si128(h, _mm_set1_epi32(0xffff)), _mm_srli_epi32(h, 16));
  };
  const __m128 lo = _mm_castsi128_ps(hash2(index)), hi = _mm_castsi128_ps(hash2(index + 2));
  // A pixel's two halves: the even and the odd 32-bit lanes.
  const __m128 even = _mm_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0));
  const __m128 odd = _mm_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1));
  const __m128i sum = _mm_add_epi32(_mm_castps_si128(even), _mm_castps_si128(odd));
  return _mm_mul_ps(
      _mm_sub_ps(_mm_mul_ps(_mm_cvtepi32_ps(sum), _mm_set1_ps(1.0f / 65536.0f)), _mm_set1_ps(2.0f)),
      _mm_set1_ps(1.7320508f));
}

}  // namespace

Renderer::Renderer(const World& world, const Rig& rig)
    : world_(world),
      rig_(rig),
      ambient_(float(world.scenario().lighting.ambient)),
      intensity_(float(world.scenario().lighting.intensity)),
      shadows_(world.scenario().lighting.shadows) {
  const SensorSpec& sensor = world.scenario().sensor;
  // The sensor's response: gray level 255 lin^(1 / 2.2) and the noise's sigma there (read noise
  // and shot noise growing with the square root of the signal), tabulated on sqrt(lin) in [0, 1]
  // where both are smooth enough for linear interpolation (well under 0.01 gray levels off).
  tone_.resize(kToneSteps + 1);
  const double read = sensor.noise_sigma, shot = sensor.shot_noise;
  for (int i = 0; i <= kToneSteps; ++i) {
    const double root = double(i) / kToneSteps;
    const double v = 255.0 * std::pow(root * root, 1.0 / 2.2);
    tone_[std::size_t(i)] = {float(v), float(std::sqrt(read * read + shot * shot * v / 128.0))};
  }
  for (Side side : {Side::kLeft, Side::kRight}) {
    const Fisheye& m = rig.camera(side).model;
    const RayImage ri = unproject_image(m);
    rays_[int(side)] = ri.rays;
    valid_[int(side)] = ri.valid;
    pixel_angle_[int(side)] = float(1.0 / std::max(m.fx(), 1.0));
    // Vignetting falls with the angle off the axis (quadratic in theta / theta_max).
    cv::Mat vig(m.height(), m.width(), CV_32F);
    for (int y = 0; y < m.height(); ++y)
      for (int x = 0; x < m.width(); ++x) {
        const cv::Vec3f r = ri.rays.at<cv::Vec3f>(y, x);
        const double theta = std::atan2(std::hypot(r[0], r[1]), r[2]);
        const double f = theta / m.max_theta_rad();
        vig.at<float>(y, x) = float(1.0 - sensor.vignetting * f * f);
      }
    vignette_[int(side)] = vig;
    // Each tile's ray cone: the mean direction and the widest angle from it, padded by two
    // pixels for the edge samples inside border pixels and for rounding.
    constexpr int kTile = CameraBins{}.tile;
    const int nx = (m.width() + kTile - 1) / kTile, ny = (m.height() + kTile - 1) / kTile;
    std::vector<TileCone>& cones = cones_[int(side)];
    cones.assign(std::size_t(nx) * std::size_t(ny), TileCone{});
    for (int ty = 0; ty < ny; ++ty)
      for (int tx = 0; tx < nx; ++tx) {
        const int x0 = tx * kTile, y0 = ty * kTile;
        const int x1 = std::min(m.width(), x0 + kTile), y1 = std::min(m.height(), y0 + kTile);
        V3 sum{0, 0, 0};
        int n = 0;
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x)
            if (ri.valid.at<unsigned char>(y, x)) {
              sum = sum + ray_at(ri.rays, y, x);
              ++n;
            }
        if (n == 0 || length(sum) < 1e-3f) continue;
        const V3 axis = normalize(sum);
        float min_cos = 1;
        for (int y = y0; y < y1; ++y)
          for (int x = x0; x < x1; ++x)
            if (ri.valid.at<unsigned char>(y, x))
              min_cos = std::min(min_cos, dot(axis, ray_at(ri.rays, y, x)));
        const float half = std::acos(std::clamp(min_cos, -1.0f, 1.0f)) +
                           2.0f * pixel_angle_[int(side)] + 1e-3f;
        if (half > 0.5f) continue;  // never culled
        TileCone& c = cones[std::size_t(ty) * std::size_t(nx) + std::size_t(tx)];
        c.axis = axis;
        c.sin_half = std::sin(half);
      }
  }
}

// Always inline: as a call, a fifth of its cost went on saving and restoring registers.
[[gnu::always_inline]] inline V3 Renderer::shade(const Scene& scene, V3 p, V3 n, V3 alb,
                                                 float baked_shadow) const {
  // Ambient light from the hall (brighter on surfaces facing up).
  float e = ambient_ * (0.6f + 0.4f * n.z);
  // The four lamps around the point; the brightest casts a shadow.
  LampLight light = world_.lamps(p, n);
  if (shadows_ && light.best > 0) {
    // Lamps are not points: a shadowed point still gets some of the lamp's light round the edge.
    // Static shadows are baked (the floor's per texel, other static surfaces' per primitive);
    // moving things cast theirs with a ray against the small dynamic tree.
    float shadow;
    if (baked_shadow >= 0) {
      shadow = baked_shadow;
      if (shadow < 1 && !scene.dynamic_bvh.empty() && scene.may_be_shadowed(p.x, p.y) &&
          scene.segment_may_meet_moving(p + n * 2e-3f, light.best_dir) &&
          scene.dynamic_bvh.any(p + n * 2e-3f, light.best_dir, kEps, 1.0f))
        shadow = 1;
    } else {
      // Scene::any, without the static tree where no static bounds stand in front of the lamp.
      const V3 from = p + n * 2e-3f;
      const bool hit = (scene.static_bvh && scene.static_may_shadow(from, light.best_dir) &&
                        scene.static_bvh->any(from, light.best_dir, kEps, 1.0f)) ||
                       scene.dynamic_bvh.any(from, light.best_dir, kEps, 1.0f);
      shadow = hit ? 1.0f : 0.0f;
    }
    light.total -= 0.85f * shadow * light.best;
  }
  e += intensity_ * light.total;
  return alb * e;
}

namespace {

// Past this many primitives a tile falls back to the BVH. A list is read nearest first and stops
// at the first hit, so even 200 entries cost a ray less than the two trees (about 1100
// instructions a ray); warehouse-busy's longest lists stay under this.
constexpr std::uint32_t kMaxTileList = 256;

// atan(x) for |x| <= 1, within 2e-8 rad (Abramowitz and Stegun 4.4.49).
inline float atan_unit(float x) {
  const float x2 = x * x;
  return x * (1.0f + x2 * (-0.3333314528f +
                           x2 * (0.1999355085f +
                                 x2 * (-0.1420889944f +
                                       x2 * (0.1065626393f +
                                             x2 * (-0.0752896400f +
                                                   x2 * (0.0429096138f +
                                                         x2 * (-0.0161657367f +
                                                               x2 * 0.0028662257f))))))));
}

// The camera's projection of world points in float with a polynomial arctangent, for binning:
// within a thousandth of a pixel of Fisheye::project, far inside the bins' padding.
struct BinProjector {
  M3 rot;  // camera_from_world rows
  V3 t;
  float fx, fy, cx, cy, k[4], max_theta;
  BinProjector(const Fisheye& m, const Rigid3& camera_from_world) {
    const Eigen::Matrix3d& r = camera_from_world.rotation();
    rot = {{float(r(0, 0)), float(r(0, 1)), float(r(0, 2))},
           {float(r(1, 0)), float(r(1, 1)), float(r(1, 2))},
           {float(r(2, 0)), float(r(2, 1)), float(r(2, 2))}};
    t = v3(camera_from_world.translation());
    fx = float(m.fx()), fy = float(m.fy()), cx = float(m.cx()), cy = float(m.cy());
    for (int i = 0; i < 4; ++i) k[i] = float(m.k()[std::size_t(i)]);
    max_theta = float(m.max_theta_rad());
  }
  // Whether p is inside the field of view; px: its pixel (also outside, as far as defined).
  bool operator()(V3 world, float& u, float& v) const {
    const V3 p = mul(rot, world) + t;
    const float r = std::sqrt(p.x * p.x + p.y * p.y);
    if (r < 1e-7f) {
      u = cx, v = cy;
      return p.z > 0;
    }
    float theta;  // atan2(r, z)
    if (p.z >= r)
      theta = atan_unit(r / p.z);
    else if (-p.z >= r)
      theta = std::numbers::pi_v<float> + atan_unit(r / p.z);
    else
      theta = 0.5f * std::numbers::pi_v<float> - atan_unit(p.z / r);
    const float t2 = theta * theta;
    const float s = theta * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))) / r;
    u = cx + fx * s * p.x;
    v = cy + fy * s * p.y;
    return theta <= max_theta;
  }
};

// Whether a ray within the cone round unit axis d from the eye e (half-angle with sine
// sin_half) may meet the box: such a ray meets a point at distance <= far from the eye only
// within far * sin_half of the axis, so the axis missing the box grown by that much proves every
// ray of the cone misses it.
bool cone_may_meet(const Aabb& box, V3 e, V3 d, float sin_half) {
  const V3 far{std::max(std::fabs(box.lo.x - e.x), std::fabs(box.hi.x - e.x)),
               std::max(std::fabs(box.lo.y - e.y), std::fabs(box.hi.y - e.y)),
               std::max(std::fabs(box.lo.z - e.z), std::fabs(box.hi.z - e.z))};
  const float r = length(far) * sin_half + 1e-3f;
  const V3 lo = box.lo - V3{r, r, r}, hi = box.hi + V3{r, r, r};
  // Slab test of the axis ray for t >= 0.
  float t0 = 0, t1 = 1e30f;
  const float dv[3] = {d.x, d.y, d.z}, ev[3] = {e.x, e.y, e.z};
  const float lv[3] = {lo.x, lo.y, lo.z}, hv[3] = {hi.x, hi.y, hi.z};
  for (int ax = 0; ax < 3; ++ax) {
    if (std::fabs(dv[ax]) < 1e-12f) {
      if (ev[ax] < lv[ax] || ev[ax] > hv[ax]) return false;
      continue;
    }
    float ta = (lv[ax] - ev[ax]) / dv[ax], tb = (hv[ax] - ev[ax]) / dv[ax];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// The same for the box's bounding sphere (centre c, radius r): tight for small boxes, which the
// test above grows by their distance. Seen from the eye the sphere spans asin(r / |c - e|) round
// its centre, so a ray of the cone may meet it only when the centre lies within the half-angle
// plus that much of the axis: cos(angle) >= cos(half + asin(r / |c - e|)), both sides times
// |c - e|. Padded by two millimetres and a tenth of a milliradian for rounding.
bool cone_may_meet_sphere(const Aabb& box, V3 e, V3 d, float cos_half, float sin_half) {
  const V3 v = box.center() - e;
  const float r = 0.5f * length(box.hi - box.lo) + 2e-3f;
  const float dist2 = dot(v, v);
  if (dist2 <= r * r) return true;
  const float slack = 1e-4f * std::sqrt(dist2);
  return dot(v, d) >= cos_half * std::sqrt(dist2 - r * r) - sin_half * r - slack;
}

// The list of the tile that holds pixel (px, py).
inline TileList tile_list(const CameraBins& b, int px, int py) {
  const int tx = std::clamp(px / b.tile, 0, b.nx - 1), ty = std::clamp(py / b.tile, 0, b.ny - 1);
  const std::size_t k = std::size_t(ty) * std::size_t(b.nx) + std::size_t(tx);
  const CameraBins::Block* blocks = b.blocks.data();
  return {blocks + b.block_start[k], blocks + b.block_start[k + 1], b.use_bvh[k] != 0};
}

// Always inline: the tracer is built for two targets (OMNI_SIM_HOT), and GCC would not inline
// this into either build by itself.
[[gnu::always_inline]] inline Hit closest_in_tile(const Scene& scene, const TileList& list, V3 o,
                                                  V3 d, float tmax) {
  const auto& prims = scene.prims;
  Hit hit;
  float best = tmax, t;
  if (list.use_bvh) {
    const Hit h = scene.closest(o, d, kEps, best);
    if (h.prim >= 0) return h;
  } else if (list.begin < list.end) {
    // Nearest first, four bounds at a time; the exact test only where the ray meets the bounds.
    const Inverse inverse_d = inverse(d);
    const Ray4 r = ray4(o, inverse_d.safe);
    const V3 inv = lanes3(inverse_d.plain);  // hit_box's reciprocals
    for (const CameraBins::Block* blk = list.begin; blk < list.end; ++blk) {
      if (blk->near[0] >= best) break;
      float tn[4];
      int hits = slab4_from_origin(*blk, r, best, tn) &
                 _mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(blk->near), _mm_set1_ps(best)));
      while (hits) {
        const int i = __builtin_ctz(unsigned(hits));
        hits &= hits - 1;
        const bool exact =
            blk->aligned >> i & 1u
                ? shape_detail::hit_box_slabs(
                      {blk->box_lo_x[i], blk->box_lo_y[i], blk->box_lo_z[i]},
                      {blk->box_hi_x[i], blk->box_hi_y[i], blk->box_hi_z[i]}, inv, kEps, best, t)
                : intersect(prims[blk->prim[i]], o, d, kEps, best, t);
        if (exact) {
          best = t;
          hit.prim = std::int32_t(blk->prim[i]);
          // The lanes the ray enters past this hit (their bounds are grown by a millimetre, far
          // more than rounding) cannot hold a closer one.
          hits &= _mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(tn), _mm_set1_ps(best)));
        }
      }
    }
  }
  hit.t = best;
  return hit;
}

}  // namespace

void Renderer::bin(const Scene& scene, Side side, CameraBins& b) const {
  const RigCamera& cam = rig_.camera(side);
  const Fisheye& m = cam.model;
  const Rigid3 world_from_camera = scene.world_from_vehicle * cam.vehicle_from_camera;
  const Rigid3 camera_from_world = world_from_camera.inverse();
  const Eigen::Vector3d eye = world_from_camera.translation();
  b.nx = (m.width() + b.tile - 1) / b.tile;
  b.ny = (m.height() + b.tile - 1) / b.tile;
  const std::size_t tiles = std::size_t(b.nx) * std::size_t(b.ny);
  const auto& prims = scene.prims;
  b.always.clear();
  struct Span {
    int x0, y0, x1, y1;  // tile range, inclusive
    float near;
  };
  std::vector<Span> spans(prims.size());
  std::vector<Aabb> boxes(prims.size());
  std::vector<float> near_of(prims.size());
  std::vector<std::uint32_t> count(tiles + 1, 0);
  const BinProjector project(m, camera_from_world);
  // In many chunks: big primitives cost three times the samples of small ones, and the static
  // ones come first.
  ThreadPool::shared().parallel_for(
      0, prims.size(),
      [&](std::size_t i0, std::size_t i1) {
        for (std::size_t i = i0; i < i1; ++i) {
          Span& sp = spans[i];
          sp.x0 = 1;  // empty unless set below
          sp.x1 = 0;
          const Aabb box = bounds(prims[i]);
          boxes[i] = box;
          const Eigen::Vector3d lo(box.lo.x, box.lo.y, box.lo.z), hi(box.hi.x, box.hi.y, box.hi.z);
          const Eigen::Vector3d ext = hi - lo;
          const Eigen::Vector3d closest = eye.cwiseMax(lo).cwiseMin(hi);
          sp.near = float((closest - eye).norm());
          near_of[i] = sp.near;
          if (ext.maxCoeff() > 6.0 || sp.near < 0.05f) {
            sp.near = -1;  // not binned by projection
            continue;
          }
          // The box's edges, sampled densely enough that the fisheye's bending stays inside the
          // pad. Where an edge leaves the field of view, the crossing is found by bisection so the
          // visible part is bounded exactly; a box wholly outside it is never binned.
          const int max_steps = ext.maxCoeff() > 1.5 ? 12 : 4;
          float u0 = 1e9f, v0 = 1e9f, u1 = -1e9f, v1 = -1e9f;
          int valid = 0;
          auto grow = [&](float u, float v) {
            u0 = std::min(u0, u);
            v0 = std::min(v0, v);
            u1 = std::max(u1, u);
            v1 = std::max(v1, v);
            ++valid;
          };
          // Corner c has the high coordinate on axis j where bit j of c is set.
          auto corner = [&](int c) {
            return V3{c & 1 ? box.hi.x : box.lo.x, c & 2 ? box.hi.y : box.lo.y,
                      c & 4 ? box.hi.z : box.lo.z};
          };
          float cu[8], cv[8];
          bool cok[8];
          for (int c = 0; c < 8; ++c) {
            cok[c] = project(corner(c), cu[c], cv[c]);
            if (cok[c]) grow(cu[c], cv[c]);
          }
          const V3 bext = box.hi - box.lo;
          // An edge's image strays from the chord between two samples' images by about
          // fx phi^2 / 8 where the samples are phi apart as seen from the eye: under 0.3 px for
          // 0.1 rad, far inside the pad. Samples 0.1 near apart are at most 0.1 rad apart, so
          // small or distant boxes need few (corners only where the whole edge is that short).
          int axis_steps[3];
          for (int axis = 0; axis < 3; ++axis)
            axis_steps[axis] = std::clamp(int(std::ceil(bext[axis] / (0.1f * sp.near))), 1,
                                          max_steps);
          for (int e = 0; e < 12; ++e) {
            const int axis = e / 4, a = (axis + 1) % 3, c = (axis + 2) % 3;
            const int steps = axis_steps[axis];
            const int c0 = (e & 1 ? 1 << a : 0) | (e & 2 ? 1 << c : 0);
            const V3 p0 = corner(c0);
            const V3 step{axis == 0 ? bext.x / float(steps) : 0.0f,
                          axis == 1 ? bext.y / float(steps) : 0.0f,
                          axis == 2 ? bext.z / float(steps) : 0.0f};
            V3 prev = p0;
            bool prev_ok = cok[c0];
            for (int k = 1; k <= steps; ++k) {
              const V3 p = k == steps ? corner(c0 | 1 << axis) : p0 + step * float(k);
              float pu, pv;
              const bool ok = k == steps ? (pu = cu[c0 | 1 << axis], pv = cv[c0 | 1 << axis],
                                            cok[c0 | 1 << axis])
                                         : project(p, pu, pv);
              if (ok && k < steps) grow(pu, pv);
              if (ok != prev_ok) {
                V3 in = prev_ok ? prev : p, out = prev_ok ? p : prev;
                float iu, iv;
                for (int it = 0; it < 10; ++it) {
                  const V3 mid = (in + out) * 0.5f;
                  (project(mid, iu, iv) ? in : out) = mid;
                }
                project(in, iu, iv);
                grow(iu, iv);
              }
              prev = p;
              prev_ok = ok;
            }
          }
          if (valid == 0) continue;  // wholly outside the field of view
          const float pad = 3.0f + 0.04f * std::max(u1 - u0, v1 - v0);
          const float tile = float(b.tile);
          sp.x0 = std::clamp(int(std::floor((u0 - pad) / tile)), 0, b.nx - 1);
          sp.y0 = std::clamp(int(std::floor((v0 - pad) / tile)), 0, b.ny - 1);
          sp.x1 = std::clamp(int(std::floor((u1 + pad) / tile)), 0, b.nx - 1);
          sp.y1 = std::clamp(int(std::floor((v1 + pad) / tile)), 0, b.ny - 1);
          if (u1 + pad < 0 || v1 + pad < 0 || u0 - pad > float(m.width()) ||
              v0 - pad > float(m.height()))
            sp.x0 = 1, sp.x1 = 0;
        }
      },
      64);
  std::vector<float> always_near;
  for (std::size_t i = 0; i < prims.size(); ++i)
    if (spans[i].near < 0) {
      b.always.push_back(std::uint32_t(i));
      always_near.push_back(near_of[i]);
    }
  // The big primitives join the lists of the tiles whose ray cones may meet them.
  // Past 32 big primitives there are no bits for them all: no culling then (all bits set).
  std::vector<std::uint32_t> always_mask(tiles, ~0u);
  if (!b.always.empty() && b.always.size() <= 32) {
    const M3 rot = world_from_camera_m3(world_from_camera);
    const V3 e = v3(eye);
    const std::vector<TileCone>& cones = cones_[int(side)];
    const std::size_t n_cones = std::min(tiles, cones.size());
    ThreadPool::shared().parallel_for(
        0, n_cones,
        [&](std::size_t k0, std::size_t k1) {
          for (std::size_t k = k0; k < k1; ++k) {
            const TileCone& c = cones[k];
            if (c.sin_half > 1) continue;
            const V3 d = mul(rot, c.axis);
            std::uint32_t mask = 0;
            for (std::size_t a = 0; a < b.always.size(); ++a)
              if (cone_may_meet(boxes[b.always[a]], e, d, c.sin_half)) mask |= 1u << a;
            always_mask[k] = mask;
          }
        },
        16);
  }
  auto sees_always = [&](std::size_t k, std::size_t a) {
    return a >= 32 || (always_mask[k] >> a & 1u);
  };
  // The lists are counted, then filled, per band of tile rows so that both passes run on every
  // core; within a tile the order is the same whatever the bands (primitives, then the big ones).
  const std::size_t bands = std::size_t(std::min(b.ny, 16));
  auto per_tile = [&](auto&& visit) {
    ThreadPool::shared().parallel_for(
        0, std::size_t(b.ny),
        [&](std::size_t r0, std::size_t r1) {
          const int band0 = int(r0), band1 = int(r1) - 1;
          for (std::size_t i = 0; i < prims.size(); ++i) {
            const Span& sp = spans[i];
            if (sp.near < 0) continue;
            for (int y = std::max(sp.y0, band0); y <= std::min(sp.y1, band1); ++y)
              for (int x = sp.x0; x <= sp.x1; ++x)
                visit(std::size_t(y) * std::size_t(b.nx) + std::size_t(x), std::uint32_t(i),
                      sp.near);
          }
          for (std::size_t a = 0; a < b.always.size(); ++a)
            for (std::size_t k = r0 * std::size_t(b.nx); k < r1 * std::size_t(b.nx); ++k)
              if (sees_always(k, a)) visit(k, b.always[a], always_near[a]);
        },
        bands);
  };
  per_tile([&](std::size_t k, std::uint32_t, float) { ++count[k]; });
  b.start.assign(tiles + 1, 0);
  for (std::size_t k = 0; k < tiles; ++k) b.start[k + 1] = b.start[k] + count[k];
  b.prim.resize(b.start[tiles]);
  b.near.resize(b.start[tiles]);
  std::vector<std::uint32_t> fill(b.start.begin(), b.start.end() - 1);
  per_tile([&](std::size_t k, std::uint32_t i, float near) {
    b.prim[fill[k]] = i;
    b.near[fill[k]++] = near;
  });
  b.use_bvh.assign(tiles, 0);
  // A projected rectangle covers tiles that no ray of theirs meets (boxes seen obliquely, long
  // thin ones across the image): the tile's ray cone drops those (conservative, so every hit
  // stays), and the rest are sorted nearest first. `count` becomes the entries kept.
  {
    const M3 rot = world_from_camera_m3(world_from_camera);
    const V3 e = v3(eye);
    const std::vector<TileCone>& cones = cones_[int(side)];
    ThreadPool::shared().parallel_for(
        0, tiles,
        [&](std::size_t k0, std::size_t k1) {
          std::vector<std::pair<float, std::uint32_t>> tmp;
          for (std::size_t k = k0; k < k1; ++k) {
            const std::uint32_t a = b.start[k], end = b.start[k + 1];
            if (end - a > kMaxTileList) {
              b.use_bvh[k] = 1;
              count[k] = 0;
              continue;
            }
            const TileCone cone = k < cones.size() ? cones[k] : TileCone{};
            const V3 axis = mul(rot, cone.axis);
            const float cos_half = std::sqrt(std::max(0.0f, 1 - cone.sin_half * cone.sin_half));
            tmp.clear();
            for (std::uint32_t j = a; j < end; ++j) {
              const Aabb& box = boxes[b.prim[j]];
              if (cone.sin_half > 1 ||
                  (cone_may_meet_sphere(box, e, axis, cos_half, cone.sin_half) &&
                   cone_may_meet(box, e, axis, cone.sin_half)))
                tmp.emplace_back(b.near[j], b.prim[j]);
            }
            std::sort(tmp.begin(), tmp.end());
            for (std::uint32_t j = 0; j < tmp.size(); ++j) {
              b.near[a + j] = tmp[j].first;
              b.prim[a + j] = tmp[j].second;
            }
            count[k] = std::uint32_t(tmp.size());
          }
        },
        64);
  }
  b.block_start.assign(tiles + 1, 0);
  for (std::size_t k = 0; k < tiles; ++k)
    b.block_start[k + 1] = b.block_start[k] + (count[k] + 3) / 4;
  b.blocks.resize(b.block_start[tiles]);
  ThreadPool::shared().parallel_for(
      0, tiles,
      [&](std::size_t k0, std::size_t k1) {
        constexpr float kGrow = 1e-3f;  // m: float rounding of the bounds never loses a hit
        const V3 from = v3(eye);  // the rays' origin, as Renderer::render has it
        for (std::size_t k = k0; k < k1; ++k) {
          const std::uint32_t a = b.start[k], e = b.start[k + 1];
          for (std::uint32_t q = b.block_start[k]; q < b.block_start[k + 1]; ++q) {
            CameraBins::Block& blk = b.blocks[q];
            blk.aligned = 0;
            for (int lane = 0; lane < 4; ++lane) {
              const std::uint32_t j = a + 4 * (q - b.block_start[k]) + std::uint32_t(lane);
              if (j >= e) {  // an empty box, never hit
                blk.lo_x[lane] = blk.lo_y[lane] = blk.lo_z[lane] = 1e30f;
                blk.hi_x[lane] = blk.hi_y[lane] = blk.hi_z[lane] = -1e30f;
                blk.near[lane] = std::numeric_limits<float>::infinity();
                blk.prim[lane] = 0;
                continue;
              }
              // The grown bound first, then the eye subtracted: the two roundings slab4 makes.
              const Aabb& box = boxes[b.prim[j]];
              const V3 lo = box.lo - V3{kGrow, kGrow, kGrow}, hi = box.hi + V3{kGrow, kGrow, kGrow};
              blk.lo_x[lane] = lo.x - from.x;
              blk.lo_y[lane] = lo.y - from.y;
              blk.lo_z[lane] = lo.z - from.z;
              blk.hi_x[lane] = hi.x - from.x;
              blk.hi_y[lane] = hi.y - from.y;
              blk.hi_z[lane] = hi.z - from.z;
              blk.near[lane] = b.near[j];
              blk.prim[lane] = b.prim[j];
              // hit_box's offsets as intersect() works them out for a ray from the eye.
              const Primitive& prim = prims[b.prim[j]];
              if (prim.aligned) {
                V3 slab_lo, slab_hi;
                shape_detail::box_slab_offsets(from - prim.center, prim.half, slab_lo, slab_hi);
                blk.box_lo_x[lane] = slab_lo.x;
                blk.box_lo_y[lane] = slab_lo.y;
                blk.box_lo_z[lane] = slab_lo.z;
                blk.box_hi_x[lane] = slab_hi.x;
                blk.box_hi_y[lane] = slab_hi.y;
                blk.box_hi_z[lane] = slab_hi.z;
                blk.aligned |= 1u << lane;
              }
            }
          }
        }
      },
      64);
}

TraceResult Renderer::trace(const Scene& scene, V3 o, V3 d, float footprint_rad,
                            const CameraBins* bins, int px, int py) const {
  if (!bins) return trace(scene, o, d, footprint_rad, nullptr, 0, {});
  const TileList tile = tile_list(*bins, px, py);
  return trace(scene, o, d, footprint_rad, &tile, 0, {});
}

namespace {
// Which face of a primitive a local normal belongs to: the dominant axis and its sign.
inline std::uint32_t face_of(V3 nl) {
  const V3 a = vabs(nl);
  const std::uint32_t axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
  return axis * 2 + (nl[int(axis)] > 0 ? 1 : 0);
}
}  // namespace

[[gnu::always_inline]] inline TraceResult Renderer::trace_inline(
    const Scene& scene, const V3& origin, const V3& dir, float footprint_rad, const TileList* tile,
    std::uint32_t same_surface, const V3& same_radiance) const {
  const V3 o = origin, d = dir;
  TraceResult r;
  const float ceiling = world_.ceiling_height();
  float tmax = 1e30f;
  int plane = 0;  // 1 floor, 2 ceiling
  if (d.z < -1e-9f) {
    tmax = -o.z / d.z;
    plane = 1;
  } else if (d.z > 1e-9f) {
    tmax = (ceiling - o.z) / d.z;
    plane = 2;
  }
  const Hit hit =
      tile ? closest_in_tile(scene, *tile, o, d, tmax) : scene.closest(o, d, kEps, tmax);
  V3 p, n, alb;
  float baked = -1;
  if (hit.prim >= 0) {
    const Primitive& prim = scene.prims[std::size_t(hit.prim)];
    r.t = hit.t;
    p = o + d * hit.t;
    const V3 q = to_local(prim, p);
    // A box's face comes with its normal; other shapes' from the normal's dominant axis.
    std::uint32_t face;
    V3 nl;
    if (prim.shape == Shape::kBox) {
      face = box_face(q, prim.half);
      nl = box_face_normal(face);
    } else {
      nl = local_normal(prim, q);
      face = face_of(nl);
    }
    r.instance = scene.prim_instance[std::size_t(hit.prim)];
    r.surface = (std::uint32_t(hit.prim) + 1) * 8 + face;
    if (r.surface == same_surface) {
      r.radiance = same_radiance;
      return r;
    }
    n = mul_t(prim.rot, nl);
    if (dot(n, d) > 0) n = -n;
    const float fp = hit.t * footprint_rad / std::max(std::fabs(dot(n, d)), 0.2f);
    alb = albedo(world_.materials()[prim.material], q, nl, prim.half, prim.seed, fp);
    baked = prim.shadow;
  } else if (plane == 1) {
    r.t = tmax;
    r.surface = 1;
    if (same_surface == 1) {
      r.radiance = same_radiance;
      return r;
    }
    p = o + d * tmax;
    p.z = 0;
    n = {0, 0, 1};
    alb = world_.floor().albedo(p.x, p.y, tmax * footprint_rad / std::max(-d.z, 0.2f));
    baked = world_.floor_shadow(p.x, p.y);
  } else if (plane == 2) {
    r.t = tmax;
    r.surface = 2;
    p = o + d * tmax;
    n = {0, 0, -1};
    const float fp = tmax * footprint_rad / std::max(d.z, 0.2f);
    alb = albedo(world_.materials()[world_.ceiling_material()], p, {0, 0, -1}, {1, 1, 1}, 3, fp);
    r.radiance = alb * 0.35f;  // lit only indirectly
    return r;
  } else {
    return r;
  }
  r.radiance = shade(scene, p, n, alb, baked);
  return r;
}

OMNI_SIM_HOT TraceResult Renderer::trace(const Scene& scene, const V3& origin, const V3& dir,
                                         float footprint_rad, const TileList* tile,
                                         std::uint32_t same_surface,
                                         const V3& same_radiance) const {
  return trace_inline(scene, origin, dir, footprint_rad, tile, same_surface, same_radiance);
}

namespace {

// The gray sensor on four pixels at once (SSE): luminance, gain and vignetting, gamma and noise
// sigma from the tone table, read and shot noise; the same operations in the same order as the
// scalar expose() in Renderer::render, so the same gray levels. Pixels outside the field of view
// are black.
// tone: the table's (gray level, sigma) pairs, steps + 1 of them.
void expose_gray4(const cv::Vec3f* rad, const float* vignette, const unsigned char* ok,
                  float gain, const float* tone, int steps, std::uint64_t noise_seed,
                  std::uint32_t index, unsigned char* dst) {
  std::int32_t valid;
  std::memcpy(&valid, ok, 4);
  if (valid == 0) {
    std::memset(dst, 0, 4);
    return;
  }
  // The four pixels' R, G, B from three loads: (r0 g0 b0 r1) (g1 b1 r2 g2) (b2 r3 g3 b3).
  const float* px = &rad[0][0];
  const __m128 p0 = _mm_loadu_ps(px), p1 = _mm_loadu_ps(px + 4), p2 = _mm_loadu_ps(px + 8);
  const __m128 r01 = _mm_shuffle_ps(p0, p0, _MM_SHUFFLE(3, 3, 3, 0));  // r0 r1 . .
  const __m128 r23 = _mm_shuffle_ps(p1, p2, _MM_SHUFFLE(1, 1, 2, 2));  // r2 . r3 .
  const __m128 red = _mm_shuffle_ps(r01, r23, _MM_SHUFFLE(2, 0, 1, 0));
  const __m128 g01 = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(0, 0, 1, 1));  // g0 . g1 .
  const __m128 g23 = _mm_shuffle_ps(p1, p2, _MM_SHUFFLE(2, 2, 3, 3));  // g2 . g3 .
  const __m128 green = _mm_shuffle_ps(g01, g23, _MM_SHUFFLE(2, 0, 2, 0));
  const __m128 b01 = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(1, 1, 2, 2));  // b0 . b1 .
  const __m128 blue = _mm_shuffle_ps(b01, p2, _MM_SHUFFLE(3, 0, 2, 0));
  const __m128 lum = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(0.2126f), red),
                                           _mm_mul_ps(_mm_set1_ps(0.7152f), green)),
                                _mm_mul_ps(_mm_set1_ps(0.0722f), blue));
  __m128 lin = _mm_mul_ps(_mm_mul_ps(lum, _mm_set1_ps(gain)), _mm_loadu_ps(vignette));
  lin = _mm_max_ps(lin, _mm_setzero_ps());
  const __m128 q =
      _mm_mul_ps(_mm_sqrt_ps(_mm_min_ps(lin, _mm_set1_ps(1.0f))), _mm_set1_ps(float(steps)));
  const __m128i i = _mm_min_epi32(_mm_cvttps_epi32(q), _mm_set1_epi32(steps - 1));
  const __m128 f = _mm_sub_ps(q, _mm_cvtepi32_ps(i));
  // Entries i and i + 1 side by side: (v, sigma, next v, next sigma) a pixel, transposed.
  // The floats' offsets 2 i, doubled in SSE; unsigned (i >= 0): the loads need no extension.
  alignas(16) std::uint32_t at[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(at), _mm_add_epi32(i, i));
  __m128 v0 = _mm_loadu_ps(tone + at[0]), s0 = _mm_loadu_ps(tone + at[1]);
  __m128 v1 = _mm_loadu_ps(tone + at[2]), s1 = _mm_loadu_ps(tone + at[3]);
  _MM_TRANSPOSE4_PS(v0, s0, v1, s1);
  const __m128 v = _mm_add_ps(v0, _mm_mul_ps(_mm_sub_ps(v1, v0), f));
  const __m128 sigma = _mm_add_ps(s0, _mm_mul_ps(_mm_sub_ps(s1, s0), f));
  const __m128 noise = pixel_noise4(noise_seed, index);
  const __m128 noisy = _mm_add_ps(v, _mm_mul_ps(sigma, noise));
  const __m128 level = _mm_add_ps(
      _mm_min_ps(_mm_max_ps(noisy, _mm_setzero_ps()), _mm_set1_ps(255.0f)), _mm_set1_ps(0.5f));
  const __m128i gray = _mm_cvttps_epi32(level);
  const __m128i inside = _mm_cmpgt_epi32(
      _mm_cvtepu8_epi32(_mm_cvtsi32_si128(valid)), _mm_setzero_si128());
  const __m128i bytes =
      _mm_packus_epi16(_mm_packus_epi32(_mm_and_si128(gray, inside), _mm_setzero_si128()),
                       _mm_setzero_si128());
  const std::int32_t packed = _mm_cvtsi128_si32(bytes);
  std::memcpy(dst, &packed, 4);
}

// expose_gray4 along a row of n pixels from index `row` on, four at a time; returns how many it
// did (a multiple of four: the rest are left to the scalar expose()).
OMNI_SIM_HOT int expose_gray_row(const cv::Vec3f* rad, const float* vignette,
                                 const unsigned char* ok, int n, float gain, const float* tone,
                                 int steps, std::uint64_t noise_seed, std::uint32_t row,
                                 unsigned char* dst) {
  int x = 0;
  for (; x + 4 <= n; x += 4)
    expose_gray4(rad + x, vignette + x, ok + x, gain, tone, steps, noise_seed,
                 row + std::uint32_t(x), dst + x);
  return x;
}

}  // namespace

// The primary rays of rows [y0, y1): every pixel's radiance, depth, instance and surface.
OMNI_SIM_HOT void Renderer::primary_rows(const Scene& scene, Side side, M3 to_world, V3 eye,
                                         const CameraBins* lists, int y0, int y1,
                                         CameraFrame& out) const {
  const cv::Mat& rays = rays_[int(side)];
  const cv::Mat& valid = valid_[int(side)];
  const float pixel_angle = pixel_angle_[int(side)];
  const int width = out.radiance.cols;
  for (int y = y0; y < y1; ++y) {
    cv::Vec3f* rad = out.radiance.ptr<cv::Vec3f>(y);
    float* dep = out.depth.ptr<float>(y);
    std::uint16_t* ins = out.instance.ptr<std::uint16_t>(y);
    std::uint32_t* srf = out.surface.ptr<std::uint32_t>(y);
    const unsigned char* ok = valid.ptr<unsigned char>(y);
    const cv::Vec3f* ray = rays.ptr<cv::Vec3f>(y);
    TileList tile;  // the list of x's tile, looked up where a tile starts
    int next_tile = 0;
    for (int x = 0; x < width; ++x) {
      if (lists && x == next_tile) {
        tile = tile_list(*lists, x, y);
        next_tile = x + lists->tile;
      }
      if (!ok[x]) {
        rad[x] = cv::Vec3f(0, 0, 0);
        dep[x] = 0;
        ins[x] = 0;
        srf[x] = 0;
        continue;
      }
      // The centre ray shares no surface's shading (surface 0 is never hit).
      const V3 dir = mul(to_world, V3{ray[x][0], ray[x][1], ray[x][2]});
      const TraceResult s =
          trace_inline(scene, eye, dir, pixel_angle, lists ? &tile : nullptr, 0, {});
      rad[x] = cv::Vec3f(s.radiance.x, s.radiance.y, s.radiance.z);
      dep[x] = s.t;
      ins[x] = s.instance;
      srf[x] = s.surface;
    }
  }
}

// Edges in rows [y0, y1): a different object or a depth jump next door. Two more rays inside
// the pixel, their directions interpolated from the neighbours' rays. Returns the edge pixels.
OMNI_SIM_HOT std::int64_t Renderer::antialias_rows(const Scene& scene, Side side, M3 to_world,
                                                   V3 eye, const CameraBins* lists, int y0, int y1,
                                                   CameraFrame& out) const {
  const cv::Mat& rays = rays_[int(side)];
  const cv::Mat& valid = valid_[int(side)];
  const float pixel_angle = pixel_angle_[int(side)];
  const int width = out.radiance.cols;
  std::int64_t n_edges = 0;
  for (int y = y0; y < y1; ++y) {
    const std::uint16_t* i0 = out.instance.ptr<std::uint16_t>(y);
    const std::uint16_t* iu = out.instance.ptr<std::uint16_t>(y - 1);
    const std::uint16_t* id = out.instance.ptr<std::uint16_t>(y + 1);
    const float* d0 = out.depth.ptr<float>(y);
    const float* du = out.depth.ptr<float>(y - 1);
    const float* dd = out.depth.ptr<float>(y + 1);
    const unsigned char* ok = valid.ptr<unsigned char>(y);
    cv::Vec3f* rad = out.radiance.ptr<cv::Vec3f>(y);
    const unsigned char* ok_u = valid.ptr<unsigned char>(y - 1);
    const unsigned char* ok_d = valid.ptr<unsigned char>(y + 1);
    const std::uint32_t* srf = out.surface.ptr<std::uint32_t>(y);
    auto antialias = [&](int x) {
      ++n_edges;
      const V3 rc = ray_at(rays, y, x);
      const V3 gx = (ray_at(rays, y, x + 1) - ray_at(rays, y, x - 1)) * 0.5f;
      const V3 gy = (ray_at(rays, y + 1, x) - ray_at(rays, y - 1, x)) * 0.5f;
      const V3 centre{rad[x][0], rad[x][1], rad[x][2]};
      const std::uint32_t centre_surface = srf[x];
      V3 sum = centre;
      const TileList tile = lists ? tile_list(*lists, x, y) : TileList{};
      // Two rays on the diagonal with the centre one: three samples a pixel (each more
      // costs a tenth of the frame: a tenth of the pixels are edges in a racked hall).
      static constexpr float kOff[2][2] = {{-0.33f, -0.33f}, {0.33f, 0.33f}};
      for (const auto& off : kOff) {
        const V3 r = normalize(rc + gx * off[0] + gy * off[1]);
        // A sample on the centre's surface (same primitive and face) takes the centre's
        // radiance: only the samples across the edge are shaded. An approximation: the
        // texture, lane paint or a moving shadow can change within a third of a pixel
        // (about 1.6 % of the pixels differ from shading every sample).
        sum = sum + trace(scene, eye, mul(to_world, r), pixel_angle, lists ? &tile : nullptr,
                          centre_surface, centre)
                        .radiance;
      }
      sum = sum * (1.0f / 3.0f);
      rad[x] = cv::Vec3f(sum.x, sum.y, sum.z);
    };
    // An edge pixel (all five of its cross valid): its instance differs from a
    // neighbour's or its depth by more than 6 %. Four pixels at a time (SSE, the same
    // comparisons); the edge pixels only read the depth and instance images.
    auto u8x4 = [](const unsigned char* q) {
      std::int32_t v;
      std::memcpy(&v, q, 4);
      return _mm_cvtepu8_epi32(_mm_cvtsi32_si128(v));
    };
    auto u16x4 = [](const std::uint16_t* q) {
      return _mm_cvtepu16_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(q)));
    };
    const __m128i zero = _mm_setzero_si128();
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    const __m128 k06 = _mm_set1_ps(0.06f);
    int x = 1;
    for (; x + 4 <= width - 1; x += 4) {
      const __m128i bad =
          _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi32(u8x4(ok + x), zero),
                                    _mm_cmpeq_epi32(u8x4(ok + x - 1), zero)),
                       _mm_or_si128(_mm_cmpeq_epi32(u8x4(ok + x + 1), zero),
                                    _mm_or_si128(_mm_cmpeq_epi32(u8x4(ok_u + x), zero),
                                                 _mm_cmpeq_epi32(u8x4(ok_d + x), zero))));
      const __m128i ic = u16x4(i0 + x);
      const __m128i same = _mm_and_si128(
          _mm_and_si128(_mm_cmpeq_epi32(ic, u16x4(i0 + x - 1)),
                        _mm_cmpeq_epi32(ic, u16x4(i0 + x + 1))),
          _mm_and_si128(_mm_cmpeq_epi32(ic, u16x4(iu + x)), _mm_cmpeq_epi32(ic, u16x4(id + x))));
      const __m128 dc = _mm_loadu_ps(d0 + x), tol = _mm_mul_ps(k06, dc);
      auto jump = [&](const float* q) {
        return _mm_cmpgt_ps(_mm_and_ps(_mm_sub_ps(dc, _mm_loadu_ps(q)), abs_mask), tol);
      };
      const __m128 jumps = _mm_or_ps(_mm_or_ps(jump(d0 + x - 1), jump(d0 + x + 1)),
                                     _mm_or_ps(jump(du + x), jump(dd + x)));
      const __m128i edge = _mm_andnot_si128(
          bad, _mm_or_si128(_mm_andnot_si128(same, _mm_set1_epi32(-1)), _mm_castps_si128(jumps)));
      int m = _mm_movemask_ps(_mm_castsi128_ps(edge));
      while (m) {
        const int i = __builtin_ctz(unsigned(m));
        m &= m - 1;
        antialias(x + i);
      }
    }
    for (; x < width - 1; ++x) {
      if (!ok[x] || !ok[x - 1] || !ok[x + 1] || !ok_u[x] || !ok_d[x]) continue;
      const float dc = d0[x], tol = 0.06f * dc;
      const bool edge = i0[x] != i0[x - 1] || i0[x] != i0[x + 1] || i0[x] != iu[x] ||
                        i0[x] != id[x] || std::fabs(dc - d0[x - 1]) > tol ||
                        std::fabs(dc - d0[x + 1]) > tol || std::fabs(dc - du[x]) > tol ||
                        std::fabs(dc - dd[x]) > tol;
      if (edge) antialias(x);
    }
  }
  return n_edges;
}

void Renderer::render(const Scene& scene, Side side, double t, std::uint64_t noise_seed,
                      CameraFrame& out) const {
  const RigCamera& cam = rig_.camera(side);
  const int w = cam.model.width(), h = cam.model.height();
  out.radiance.create(h, w, CV_32FC3);
  out.depth.create(h, w, CV_32F);
  out.instance.create(h, w, CV_16U);
  out.surface.create(h, w, CV_32S);
  const Rigid3 world_from_camera = scene.world_from_vehicle * cam.vehicle_from_camera;
  const M3 rot = world_from_camera_m3(world_from_camera);
  const V3 origin = v3(world_from_camera.translation());
  const cv::Mat& valid = valid_[int(side)];
  ThreadPool& pool = ThreadPool::shared();
  const std::size_t chunks = std::size_t(std::max(1, h / 8));
  using Clock = std::chrono::steady_clock;
  auto lap = [t0 = Clock::now()]() mutable {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - t0).count();
    t0 = now;
    return s;
  };
  out.stats = RenderStats{};
  CameraBins bins;
  const CameraBins* bp = nullptr;
  if (use_tiles_) {
    bin(scene, side, bins);
    bp = &bins;
  }
  out.stats.bin_s = lap();

  pool.parallel_for(
      0, std::size_t(h),
      [&](std::size_t y0, std::size_t y1) {
        primary_rows(scene, side, rot, origin, bp, int(y0), int(y1), out);
      },
      chunks);
  out.stats.primary_s = lap();

  std::atomic<std::int64_t> edges{0};
  if (world_.scenario().sensor.antialias) {
    pool.parallel_for(
        1, std::size_t(h - 1),
        [&](std::size_t y0, std::size_t y1) {
          edges += antialias_rows(scene, side, rot, origin, bp, int(y0), int(y1), out);
        },
        chunks);
  }
  out.stats.edge_pixels = edges;
  out.stats.antialias_s = lap();

  // The sensor.
  const SensorSpec& sn = world_.scenario().sensor;
  double gain =
      sn.exposure * (1.0 + sn.exposure_variation * std::sin(2 * std::numbers::pi * t / sn.exposure_period_s));
  if (side == Side::kRight) gain *= sn.right_gain;
  // Linear light per channel; gray images without blur take the luminance straight from the
  // radiance inside the loop below (one pass over the image instead of three).
  const bool fused = !sn.color && sn.blur_sigma_px <= 0;
  cv::Mat light;  // the radiance's channels are R, G, B
  if (sn.color)
    light = out.radiance;
  else if (!fused)
    cv::transform(out.radiance, light, cv::Matx13f(0.2126f, 0.7152f, 0.0722f));
  if (sn.blur_sigma_px > 0) cv::GaussianBlur(light, light, cv::Size(), sn.blur_sigma_px);
  const cv::Mat& vig = vignette_[int(side)];
  const int ch = sn.color ? 3 : 1;
  out.image.create(h, w, sn.color ? CV_8UC3 : CV_8U);
  const float g = float(gain) * kExposureScale;
  const ToneEntry* tone = tone_.data();
  static_assert(sizeof(ToneEntry) == 2 * sizeof(float), "expose_gray4 reads the pairs as floats");
  // Gray level of linear light `lin` (already scaled by gain and vignetting), with noise.
  auto expose = [tone, noise_seed](float lin, std::uint32_t index) {
    lin = std::max(0.0f, lin);
    // Gamma and noise level from the table, on the square root of the light.
    const float q = std::sqrt(std::min(lin, 1.0f)) * float(kToneSteps);
    const int i = std::min(int(q), kToneSteps - 1);
    const float f = q - float(i);
    const float v = tone[i].v + (tone[i + 1].v - tone[i].v) * f;
    const float sigma = tone[i].sigma + (tone[i + 1].sigma - tone[i].sigma) * f;
    const float noisy = v + sigma * pixel_noise(noise_seed, index);
    return static_cast<unsigned char>(int(std::clamp(noisy, 0.0f, 255.0f) + 0.5f));
  };
  pool.parallel_for(
      0, std::size_t(h),
      [&](std::size_t y0, std::size_t y1) {
        for (int y = int(y0); y < int(y1); ++y) {
          const float* vg = vig.ptr<float>(y);
          const unsigned char* ok = valid.ptr<unsigned char>(y);
          unsigned char* dst = out.image.ptr<unsigned char>(y);
          const std::uint32_t row = std::uint32_t(y * w * ch);
          if (fused) {
            const cv::Vec3f* rad = out.radiance.ptr<cv::Vec3f>(y);
            int x = expose_gray_row(rad, vg, ok, w, g, &tone->v, kToneSteps, noise_seed, row, dst);
            for (; x < w; ++x) {
              if (!ok[x]) {
                dst[x] = 0;
                continue;
              }
              const float lum = 0.2126f * rad[x][0] + 0.7152f * rad[x][1] + 0.0722f * rad[x][2];
              dst[x] = expose(lum * g * vg[x], row + std::uint32_t(x));
            }
            continue;
          }
          const float* li = light.ptr<float>(y);
          for (int x = 0; x < w; ++x)
            for (int c = 0; c < ch; ++c) {
              // Colour images are written B, G, R; the radiance is R, G, B.
              const int src = sn.color ? 2 - c : 0;
              dst[x * ch + c] = ok[x] ? expose(li[x * ch + src] * g * vg[x],
                                               row + std::uint32_t(x * ch + c))
                                      : 0;
            }
        }
      },
      chunks);
  out.stats.sensor_s = lap();
}

OMNI_SIM_HOT double Renderer::unoccluded_pixels(const Scene& scene, Side side, const Bvh& alone,
                                                const cv::Rect& rect, int stride) const {
  const RigCamera& cam = rig_.camera(side);
  const Rigid3 world_from_camera = scene.world_from_vehicle * cam.vehicle_from_camera;
  const M3 rot = world_from_camera_m3(world_from_camera);
  const V3 origin = v3(world_from_camera.translation());
  const cv::Mat& rays = rays_[int(side)];
  const cv::Mat& valid = valid_[int(side)];
  std::int64_t count = 0;
  for (int y = rect.y; y < rect.y + rect.height; y += stride)
    for (int x = rect.x; x < rect.x + rect.width; x += stride) {
      if (!valid.at<unsigned char>(y, x)) continue;
      const V3 d = mul(rot, ray_at(rays, y, x));
      if (alone.any(origin, d, kEps, 1e30f)) ++count;
    }
  return double(count) * stride * stride;
}

}  // namespace omni::sim
