#include "omni/dem/dem.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "omni/camera/rig.hpp"
#include "omni/core/random.hpp"
#include "omni/core/thread_pool.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace omni {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Smaller clouds are binned in fewer parts: below this a part is not worth a thread.
constexpr std::size_t kMinPointsPerPart = 20000;

// Where a point falls in the grid: the cell, or `off_grid` off the grid or outside the height band
// about the seed plane. The float arithmetic is the binning's; the SIMD paths do the same
// operations in the same order, so all give the same cells (and Dem::CellLocator, whose
// constants fill this one's grid fields).
struct PointLocator {
  float ox, oy, inv_cell, fcols, frows;  // grid corner (m), 1 / cell size, grid size (cells)
  float sa, sb, sc, zmin, zmax;          // seed plane z = sa x + sb y + sc; band about it (m)
  std::int32_t cols, off_grid;

  Dem::Binned locate(const CloudPoint& cp) const {
    const float x = cp.p_vehicle.x(), y = cp.p_vehicle.y(), z = cp.p_vehicle.z();
    const float fx = (x - ox) * inv_cell, fy = (y - oy) * inv_cell;
    const float dz = z - (sa * x + sb * y + sc);
    // Written so that NaN fails every test.
    if (!(fx >= 0.0f && fx < fcols && fy >= 0.0f && fy < frows && dz >= zmin && dz <= zmax))
      return {off_grid, z};
    return {static_cast<std::int32_t>(fy) * cols + static_cast<std::int32_t>(fx), z};
  }

  void locate_scalar(const CloudPoint* pts, std::size_t n, Dem::Binned* out) const {
    for (std::size_t j = 0; j < n; ++j) out[j] = locate(pts[j]);
  }

#if defined(__SSE4_1__)
  // Four points at a time: a point's x, y, z and confidence are one 16-byte load; four of them
  // transpose into lanes.
  void locate_sse(const CloudPoint* pts, std::size_t n, Dem::Binned* out) const {
    static_assert(sizeof(CloudPoint) >= 4 * sizeof(float) && sizeof(Dem::Binned) == 8);
    std::size_t j = 0;
    const __m128 vox = _mm_set1_ps(ox), voy = _mm_set1_ps(oy), vinv = _mm_set1_ps(inv_cell);
    const __m128 vcols = _mm_set1_ps(fcols), vrows = _mm_set1_ps(frows), zero = _mm_setzero_ps();
    const __m128 vsa = _mm_set1_ps(sa), vsb = _mm_set1_ps(sb), vsc = _mm_set1_ps(sc);
    const __m128 vzmin = _mm_set1_ps(zmin), vzmax = _mm_set1_ps(zmax);
    const __m128i icols = _mm_set1_epi32(cols), ioff = _mm_set1_epi32(off_grid);
    for (; j + 4 <= n; j += 4) {
      __m128 x = _mm_loadu_ps(pts[j].p_vehicle.data()), y = _mm_loadu_ps(pts[j + 1].p_vehicle.data());
      __m128 z = _mm_loadu_ps(pts[j + 2].p_vehicle.data()), c = _mm_loadu_ps(pts[j + 3].p_vehicle.data());
      _MM_TRANSPOSE4_PS(x, y, z, c);
      const __m128 fx = _mm_mul_ps(_mm_sub_ps(x, vox), vinv), fy = _mm_mul_ps(_mm_sub_ps(y, voy), vinv);
      const __m128 seed = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vsa, x), _mm_mul_ps(vsb, y)), vsc);
      const __m128 dz = _mm_sub_ps(z, seed);
      // Ordered comparisons: NaN fails them all.
      const __m128 in_x = _mm_and_ps(_mm_cmpge_ps(fx, zero), _mm_cmplt_ps(fx, vcols));
      const __m128 in_y = _mm_and_ps(_mm_cmpge_ps(fy, zero), _mm_cmplt_ps(fy, vrows));
      const __m128 in_z = _mm_and_ps(_mm_cmpge_ps(dz, vzmin), _mm_cmple_ps(dz, vzmax));
      const __m128 inside = _mm_and_ps(_mm_and_ps(in_x, in_y), in_z);
      // Lanes outside are zeroed before the conversion (which would overflow), then replaced.
      const __m128i col = _mm_cvttps_epi32(_mm_and_ps(inside, fx));
      const __m128i row = _mm_cvttps_epi32(_mm_and_ps(inside, fy));
      const __m128i cell = _mm_blendv_epi8(ioff, _mm_add_epi32(_mm_mullo_epi32(row, icols), col),
                                           _mm_castps_si128(inside));
      // (cell, z) pairs, two per store.
      const __m128i zi = _mm_castps_si128(z);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + j), _mm_unpacklo_epi32(cell, zi));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + j + 2), _mm_unpackhi_epi32(cell, zi));
    }
    locate_scalar(pts + j, n - j, out + j);
  }
#endif

#if defined(__x86_64__)
  // Points p[0] and p[4] (x, y, z, confidence each) in the low and high lanes.
  [[gnu::target("avx2")]] static __m256 load_two(const CloudPoint* p) {
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p[0].p_vehicle.data())),
                                _mm_loadu_ps(p[4].p_vehicle.data()), 1);
  }

  // Eight points at a time, the SSE path's operations on 256-bit registers: points j..j+3 in the
  // low 128-bit lanes, j+4..j+7 in the high ones, so the transpose works within lanes.
  [[gnu::target("avx2")]] void locate_avx2(const CloudPoint* pts, std::size_t n,
                                           Dem::Binned* out) const {
    std::size_t j = 0;
    const __m256 vox = _mm256_set1_ps(ox), voy = _mm256_set1_ps(oy);
    const __m256 vinv = _mm256_set1_ps(inv_cell);
    const __m256 vcols = _mm256_set1_ps(fcols), vrows = _mm256_set1_ps(frows);
    const __m256 zero = _mm256_setzero_ps();
    const __m256 vsa = _mm256_set1_ps(sa), vsb = _mm256_set1_ps(sb), vsc = _mm256_set1_ps(sc);
    const __m256 vzmin = _mm256_set1_ps(zmin), vzmax = _mm256_set1_ps(zmax);
    const __m256i icols = _mm256_set1_epi32(cols), ioff = _mm256_set1_epi32(off_grid);
    for (; j + 8 <= n; j += 8) {
      const __m256 r0 = load_two(pts + j), r1 = load_two(pts + j + 1);
      const __m256 r2 = load_two(pts + j + 2), r3 = load_two(pts + j + 3);
      const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);  // x y, z c
      const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
      const __m256 x = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
      const __m256 y = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
      const __m256 z = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
      const __m256 fx = _mm256_mul_ps(_mm256_sub_ps(x, vox), vinv);
      const __m256 fy = _mm256_mul_ps(_mm256_sub_ps(y, voy), vinv);
      const __m256 seed =
          _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vsa, x), _mm256_mul_ps(vsb, y)), vsc);
      const __m256 dz = _mm256_sub_ps(z, seed);
      const __m256 in_x = _mm256_and_ps(_mm256_cmp_ps(fx, zero, _CMP_GE_OQ),
                                        _mm256_cmp_ps(fx, vcols, _CMP_LT_OQ));
      const __m256 in_y = _mm256_and_ps(_mm256_cmp_ps(fy, zero, _CMP_GE_OQ),
                                        _mm256_cmp_ps(fy, vrows, _CMP_LT_OQ));
      const __m256 in_z = _mm256_and_ps(_mm256_cmp_ps(dz, vzmin, _CMP_GE_OQ),
                                        _mm256_cmp_ps(dz, vzmax, _CMP_LE_OQ));
      const __m256 inside = _mm256_and_ps(_mm256_and_ps(in_x, in_y), in_z);
      const __m256i col = _mm256_cvttps_epi32(_mm256_and_ps(inside, fx));
      const __m256i row = _mm256_cvttps_epi32(_mm256_and_ps(inside, fy));
      const __m256i cell = _mm256_blendv_epi8(
          ioff, _mm256_add_epi32(_mm256_mullo_epi32(row, icols), col), _mm256_castps_si256(inside));
      const __m256i zi = _mm256_castps_si256(z);
      const __m256i lo = _mm256_unpacklo_epi32(cell, zi);  // pairs j, j+1 | j+4, j+5
      const __m256i hi = _mm256_unpackhi_epi32(cell, zi);  // pairs j+2, j+3 | j+6, j+7
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + j),
                          _mm256_permute2x128_si256(lo, hi, 0x20));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + j + 4),
                          _mm256_permute2x128_si256(lo, hi, 0x31));
    }
    locate_scalar(pts + j, n - j, out + j);
  }
#endif
};

// Adds located points to their cells' statistics, without a branch: points off the grid go to
// the statistics' last entry, which nothing reads, and those in unclassified cells are cleared
// afterwards. Inlined into each instruction set's binning loop.
[[gnu::always_inline]] inline void add_to_cells(const Dem::Binned* bn, std::size_t n,
                                                CellStats* stats) {
  for (std::size_t j = 0; j < n; ++j) {
    const Dem::Binned b = bn[j];
    const float z = b.z;
    CellStats& s = stats[b.cell];
    ++s.count;
    s.sum_z += z;
    s.sum_zz += z * z;
    s.max2_z = std::max(s.max2_z, std::min(s.max_z, z));
    s.max_z = std::max(s.max_z, z);
    s.min_z = std::min(s.min_z, z);
  }
}

// Points a block: located, then added while their (cell, z) pairs are still in the L1 cache.
constexpr std::size_t kBinBlock = 1024;

void bin_points_baseline(const PointLocator& l, const CloudPoint* pts, std::size_t n,
                         Dem::Binned* out, CellStats* stats, bool simd) {
  for (std::size_t b = 0; b < n; b += kBinBlock) {
    const std::size_t m = std::min(kBinBlock, n - b);
#if defined(__SSE4_1__)
    if (simd) {
      l.locate_sse(pts + b, m, out + b);
    } else {
      l.locate_scalar(pts + b, m, out + b);
    }
#else
    (void)simd;
    l.locate_scalar(pts + b, m, out + b);
#endif
    add_to_cells(out + b, m, stats);
  }
}

#if defined(__x86_64__)
// The same with AVX2, whose three-operand encoding also spares the statistics loop's copies.
[[gnu::target("avx2")]] void bin_points_avx2(const PointLocator& l, const CloudPoint* pts,
                                             std::size_t n, Dem::Binned* out,
                                             CellStats* stats) {
  for (std::size_t b = 0; b < n; b += kBinBlock) {
    const std::size_t m = std::min(kBinBlock, n - b);
    l.locate_avx2(pts + b, m, out + b);
    add_to_cells(out + b, m, stats);
  }
}
#endif

std::atomic<DemSimd> g_dem_simd{DemSimd::kBest};

// The instruction set the point loops and the RANSAC scoring use this call.
DemSimd dem_simd() {
  const DemSimd want = g_dem_simd.load(std::memory_order_relaxed);
#if defined(__x86_64__)
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  if (want == DemSimd::kBest) return has_avx2 ? DemSimd::kAvx2 : DemSimd::kSse41;
  if (want == DemSimd::kAvx2 && !has_avx2) return DemSimd::kSse41;
#else
  if (want == DemSimd::kBest || want == DemSimd::kAvx2) return DemSimd::kSse41;
#endif
  return want;
}

void bin_points(const PointLocator& l, const CloudPoint* pts, std::size_t n, Dem::Binned* out,
                CellStats* stats) {
  const DemSimd simd = dem_simd();
#if defined(__x86_64__)
  if (simd == DemSimd::kAvx2) return bin_points_avx2(l, pts, n, out, stats);
#endif
  bin_points_baseline(l, pts, n, out, stats, simd != DemSimd::kScalar);
}

// Pass 2: above[cell] counts the points higher than thr[cell]. Most points are ground, lower
// than even the lowest threshold thr_min: four at a time are tested against it, and only groups
// with one above look up their cells' (a branch mostly not taken; objects' points come in runs,
// so a group is added whole, without a branch per point). Any point above its cell's threshold is
// above thr_min, so the counts are those of testing every point; the scalar, SSE4.1 and AVX2
// loops count the same.

// Four points added whole.
[[gnu::always_inline]] inline void add_above(const Dem::Binned* b, const float* thr,
                                             std::int32_t* above) {
  for (int k = 0; k < 4; ++k) above[b[k].cell] += b[k].z > thr[b[k].cell];
}

void count_above_scalar(const Dem::Binned* b, std::size_t j, std::size_t n, const float* thr,
                        float thr_min, std::int32_t* above) {
  for (; j < n; ++j)
    if (b[j].z > thr_min && b[j].z > thr[b[j].cell]) ++above[b[j].cell];
}

#if defined(__SSE4_1__)
void count_above_sse(const Dem::Binned* b, std::size_t n, const float* thr, float thr_min,
                     std::int32_t* above) {
  const __m128 vmin = _mm_set1_ps(thr_min);
  std::size_t j = 0;
  for (; j + 4 <= n; j += 4) {
    // (cell, z) pairs, two a load: the odd lanes are the heights.
    const __m128 p01 = _mm_loadu_ps(reinterpret_cast<const float*>(b + j));
    const __m128 p23 = _mm_loadu_ps(reinterpret_cast<const float*>(b + j + 2));
    const __m128 z = _mm_shuffle_ps(p01, p23, _MM_SHUFFLE(3, 1, 3, 1));
    if (_mm_movemask_ps(_mm_cmpgt_ps(z, vmin)) != 0) add_above(b + j, thr, above);
  }
  count_above_scalar(b, j, n, thr, thr_min, above);
}
#endif

#if defined(__x86_64__)
// Eight heights a test; each group of four with one above its threshold is added.
[[gnu::target("avx2")]] void count_above_avx2(const Dem::Binned* b, std::size_t n,
                                              const float* thr, float thr_min,
                                              std::int32_t* above) {
  const __m256 vmin = _mm256_set1_ps(thr_min);
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 p0 = _mm256_loadu_ps(reinterpret_cast<const float*>(b + j));
    const __m256 p1 = _mm256_loadu_ps(reinterpret_cast<const float*>(b + j + 4));
    // Lanes: z of points j, j+1, j+4, j+5 | j+2, j+3, j+6, j+7.
    const __m256 z = _mm256_shuffle_ps(p0, p1, _MM_SHUFFLE(3, 1, 3, 1));
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(z, vmin, _CMP_GT_OQ));
    if (mask == 0) continue;
    if (mask & 0x33) add_above(b + j, thr, above);
    if (mask & 0xcc) add_above(b + j + 4, thr, above);
  }
  count_above_scalar(b, j, n, thr, thr_min, above);
}
#endif

void count_above(const Dem::Binned* b, std::size_t n, const float* thr, float thr_min,
                 std::int32_t* above) {
  const DemSimd simd = dem_simd();
#if defined(__x86_64__)
  if (simd == DemSimd::kAvx2) return count_above_avx2(b, n, thr, thr_min, above);
#endif
#if defined(__SSE4_1__)
  if (simd != DemSimd::kScalar) return count_above_sse(b, n, thr, thr_min, above);
#endif
  count_above_scalar(b, 0, n, thr, thr_min, above);
}

// The classification's sparse passes test eight cells at a time (bytes of a uint64_t): a mask
// with the top bit of each byte whose cell may qualify; a group with none is skipped, and the
// others' cells are tested one by one, so the mask may have false positives but no misses.
constexpr std::uint64_t kByteOnes = 0x0101010101010101ULL, kByteTops = 0x8080808080808080ULL;

std::uint64_t load8(const void* p) {
  std::uint64_t x;
  std::memcpy(&x, p, sizeof(x));
  return x;
}

// Bytes >= k, for bytes and k in [1, 128].
std::uint64_t bytes_at_least(std::uint64_t x, unsigned k) {
  return (x + kByteOnes * (128 - k)) & kByteTops;
}

// Bytes equal to v (exact: no borrow between bytes).
std::uint64_t bytes_equal(std::uint64_t x, std::uint8_t v) {
  const std::uint64_t y = x ^ (kByteOnes * v);
  return ~(((y & ~kByteTops) + ~kByteTops) | y) & kByteTops;
}

// Calls visit(i) for the cells of [begin, end) that mask8(i) (eight cells from i) flags, in order,
// and for every cell of the last incomplete group; visit tests the cell's whole condition.
template <class Mask, class Visit>
[[gnu::always_inline]] inline void for_each_flagged(int begin, int end, Mask&& mask8,
                                                    Visit&& visit) {
  int i = begin;
  for (; i + 8 <= end; i += 8)
    for (std::uint64_t m = mask8(i); m != 0; m &= m - 1) visit(i + __builtin_ctzll(m) / 8);
  for (; i < end; ++i) visit(i);
}

}  // namespace

void set_dem_simd(DemSimd simd) { g_dem_simd.store(simd, std::memory_order_relaxed); }

void GroundOptions::check() const {
  require(seed_band_m > 0, "seed_band_m", "a positive number of metres");
  require(max_tilt_deg >= 0 && max_tilt_deg <= 30, "max_tilt_deg", "degrees in [0, 30]");
  require(max_offset_m > 0, "max_offset_m", "a positive number of metres");
  require(max_cell_spread_m > 0, "max_cell_spread_m", "a positive number of metres");
  require(inlier_m > 0, "inlier_m", "a positive number of metres");
  require(ransac_iterations >= 1 && ransac_iterations <= 10000, "ransac_iterations",
          "an integer in [1, 10000]");
  require(max_samples >= 10 && max_samples <= 1000000, "max_samples",
          "an integer in [10, 1000000]");
  require(irls_iterations >= 0 && irls_iterations <= 20, "irls_iterations",
          "an integer in [0, 20]");
  require(min_cells >= 3 && min_cells <= 1000000, "min_cells", "an integer in [3, 1000000]");
  require(seed >= 0, "seed", "a non-negative integer");
}

void DemOptions::check() const {
  require(cell_size_m >= 0.02 && cell_size_m <= 1.0, "cell_size_m", "metres in [0.02, 1]");
  require(bin_parts >= 1 && bin_parts <= 16, "bin_parts", "an integer in [1, 16]");
  require(aoi_radii_m[0] > 0 && aoi_radii_m[1] > 0, "aoi_radii_m", "two positive radii (m)");
  require(aoi_radii_m[0] / cell_size_m <= 5000 && aoi_radii_m[1] / cell_size_m <= 5000,
          "aoi_radii_m", "at most 5000 cells per radius");
  require(context_margin_m >= 0 && context_margin_m <= 5, "context_margin_m", "metres in [0, 5]");
  require(ego_box_m[0] <= ego_box_m[1] && ego_box_m[2] <= ego_box_m[3], "ego_box_m",
          "x_min <= x_max and y_min <= y_max");
  require(ego_shadow_m[0] <= ego_shadow_m[1] && ego_shadow_m[2] <= ego_shadow_m[3], "ego_shadow_m",
          "x_min <= x_max and y_min <= y_max");
  require(camera_height_m > 0, "camera_height_m", "a positive height (m)");
  require(max_z_m > min_z_m, "max_z_m", "greater than min_z_m");
  require(noise_base_m >= 0, "noise_base_m", "a non-negative number of metres");
  require(noise_quad_per_m >= 0, "noise_quad_per_m", "a non-negative number");
  require(noise_ring_m >= 0.1 && noise_ring_m <= 5, "noise_ring_m", "metres in [0.1, 5]");
  require(noise_max_mean_m >= 0 && std::isfinite(noise_max_mean_m), "noise_max_mean_m",
          "a non-negative height (m)");
  require(noise_min_floor_fraction >= 0 && noise_min_floor_fraction <= 1,
          "noise_min_floor_fraction", "a fraction in [0, 1]");
  require(obstacle_height_m > 0, "obstacle_height_m", "a positive number of metres");
  require(obstacle_sigmas >= 0, "obstacle_sigmas", "a non-negative number");
  require(mean_sigmas >= 0, "mean_sigmas", "a non-negative number");
  require(pool_radius_cells >= 0 && pool_radius_cells <= 5, "pool_radius_cells",
          "a whole number of cells in [0, 5]");
  require(pool_height_m > 0, "pool_height_m", "a positive number of metres");
  require(pool_sigmas >= 0, "pool_sigmas", "a non-negative number");
  require(open_min_sigma_m >= 0, "open_min_sigma_m", "a non-negative number of metres");
  require(occlusion_margin_m >= 0, "occlusion_margin_m", "a non-negative number of metres");
  require(occlusion_step_deg >= 0.05 && occlusion_step_deg <= 5, "occlusion_step_deg",
          "degrees in [0.05, 5]");
  require(min_points_ref > 0, "min_points_ref", "a positive number of points");
  require(ref_range_m > 0, "ref_range_m", "a positive range (m)");
  require(density_exponent >= 0 && density_exponent <= 4, "density_exponent", "a number in [0, 4]");
  require(min_points_floor >= 1, "min_points_floor", "an integer >= 1");
  require(obstacle_min_points >= 1, "obstacle_min_points", "an integer >= 1");
  require(obstacle_min_fraction > 0 && obstacle_min_fraction <= 1, "obstacle_min_fraction",
          "a fraction in (0, 1]");
  require(min_obstacle_neighbors >= 0 && min_obstacle_neighbors <= 8, "min_obstacle_neighbors",
          "an integer in [0, 8]");
  require(fill_min_neighbors >= 0 && fill_min_neighbors <= 8, "fill_min_neighbors",
          "an integer in [0, 8]");
  require(open_min_neighbors >= 0 && open_min_neighbors <= 8, "open_min_neighbors",
          "an integer in [0, 8]");
  require(ground_fill_min_neighbors >= 0 && ground_fill_min_neighbors <= 8,
          "ground_fill_min_neighbors", "an integer in [0, 8]");
}

double DemOptions::sigma_at(double range_m) const {
  const double r = std::max(range_m, camera_height_m);
  return (noise_base_m + noise_quad_per_m * r * r) * camera_height_m / r;
}

double DemOptions::obstacle_threshold_at(double range_m) const {
  return std::max(obstacle_height_m, obstacle_sigmas * sigma_at(range_m));
}

double DemOptions::min_points_at(double range_m) const {
  const double r = std::max(range_m, 1e-3);
  return std::max<double>(min_points_floor,
                          min_points_ref * std::pow(ref_range_m / r, density_exponent));
}

double DemOptions::obstacle_points_at(double range_m) const {
  const double r = std::max(range_m, 1e-3);
  return std::max(1.0, obstacle_min_points * std::pow(ref_range_m / r, density_exponent));
}

DemOptions dem_options_for_rig(const Rig& rig, DemOptions base) {
  const Eigen::Vector3d cams[2] = {rig.left().vehicle_from_camera.translation(),
                                   rig.right().vehicle_from_camera.translation()};
  base.camera_height_m = 0.5 * (cams[0].z() + cams[1].z());
  const EgoBody& body = rig.body();
  if (!(body.size.x() > 0 && body.size.y() > 0)) {
    base.ego_box_m = {0, 0, 0, 0};
    base.ego_shadow_m = {0, 0, 0, 0};
    return base;
  }
  // Not only the body's footprint but also the floor its top hides from each camera: the top
  // rectangle projected from the camera onto the ground (similar triangles, factor H / (H - top)).
  const double x0 = body.center.x() - body.size.x() / 2, x1 = body.center.x() + body.size.x() / 2;
  const double y0 = body.center.y() - body.size.y() / 2, y1 = body.center.y() + body.size.y() / 2;
  const double top = body.center.z() + body.size.z() / 2;
  std::array<double, 4> box{x0, x1, y0, y1};
  for (const Eigen::Vector3d& c : cams) {
    if (c.z() <= top + 0.1) continue;  // a camera not above the body: no usable shadow model
    const double s = c.z() / (c.z() - top);
    box[0] = std::min(box[0], c.x() + (x0 - c.x()) * s);
    box[1] = std::max(box[1], c.x() + (x1 - c.x()) * s);
    box[2] = std::min(box[2], c.y() + (y0 - c.y()) * s);
    box[3] = std::max(box[3], c.y() + (y1 - c.y()) * s);
  }
  base.ego_box_m = {x0, x1, y0, y1};
  base.ego_shadow_m = box;
  return base;
}

float CellStats::spread_m() const {
  if (count < 2) return 0.0f;
  const float m = sum_z / count;
  return std::sqrt(std::max(0.0f, sum_zz / count - m * m));
}

double GroundModel::tilt_deg() const {
  return std::acos(std::clamp(normal().z(), -1.0, 1.0)) / kDegToRad;
}

int Dem::count(CellState s) const {
  int n = 0;
  for (int i = 0; i < num_cells(); ++i) n += (aoi_[i] && state_[i] == s);
  return n;
}

bool Dem::cell_of(double x, double y, int& col, int& row) const {
  const double fx = (x - origin_x_) / cell_size(), fy = (y - origin_y_) / cell_size();
  if (!(fx >= 0 && fx < cols_ && fy >= 0 && fy < rows_)) return false;
  col = static_cast<int>(fx);
  row = static_cast<int>(fy);
  return true;
}

bool Dem::same_geometry(const DemOptions& o) const {
  const DemOptions& p = options_;
  return configured_ && p.cell_size_m == o.cell_size_m && p.aoi_radii_m == o.aoi_radii_m &&
         p.context_margin_m == o.context_margin_m &&
         p.ego_box_m == o.ego_box_m && p.ego_shadow_m == o.ego_shadow_m &&
         p.camera_height_m == o.camera_height_m &&
         p.noise_base_m == o.noise_base_m && p.noise_quad_per_m == o.noise_quad_per_m &&
         p.obstacle_height_m == o.obstacle_height_m && p.obstacle_sigmas == o.obstacle_sigmas &&
         p.min_points_ref == o.min_points_ref && p.ref_range_m == o.ref_range_m &&
         p.density_exponent == o.density_exponent && p.min_points_floor == o.min_points_floor &&
         p.obstacle_min_points == o.obstacle_min_points && p.noise_ring_m == o.noise_ring_m &&
         p.occlusion_step_deg == o.occlusion_step_deg;
}

void Dem::reset(const DemOptions& o) {
  // Cheap enough per frame, and options may change between frames.
  o.check();
  o.ground.check();
  if (!same_geometry(o)) {
    options_ = o;  // first: the cell look-ups below (cell_of, cell_center) read its cell size
    const double cs = o.cell_size_m;
    // The grid is the bounding box of the ellipse grown by the context margin; radii that are a
    // whole number of cells give a grid symmetric about the origin.
    const double mx = o.aoi_radii_m[0] + o.context_margin_m, my = o.aoi_radii_m[1] + o.context_margin_m;
    const int half_cols = static_cast<int>(std::ceil(mx / cs - 1e-6));
    const int half_rows = static_cast<int>(std::ceil(my / cs - 1e-6));
    cols_ = 2 * half_cols;
    rows_ = 2 * half_rows;
    origin_x_ = -half_cols * cs;
    origin_y_ = -half_rows * cs;
    const std::size_t n = static_cast<std::size_t>(cols_) * rows_;
    aoi_.assign(n, 0);
    classified_.assign(n + 1, 0);
    shadow_.assign(n, 0);
    edge_.assign(n, 0);
    range_.assign(n, 0.0f);
    dist_.assign(n, 0.0f);
    sigma_.assign(n, 0.0f);
    frame_sigma_.assign(n, 0.0f);
    ring_.assign(n, 0);
    min_points_.assign(n, 0.0f);
    obstacle_points_.assign(n, 0.0f);
    threshold_.assign(n, 0.0f);
    // One more: points off the grid are binned there. +inf there and in unclassified cells:
    // their points are never counted.
    point_threshold_.assign(n + 1, std::numeric_limits<float>::infinity());
    height_.assign(n, 0.0f);
    slack_.assign(n, std::numeric_limits<float>::quiet_NaN());
    state_.assign(n, CellState::kUnknown);
    stats_.assign(n + 1, CellStats{});  // the last: points off the grid, never read
    above_.assign(n + 1, 0);
    const double rx = o.aoi_radii_m[0], ry = o.aoi_radii_m[1];
    const bool has_ego = o.ego_box_m[1] > o.ego_box_m[0] && o.ego_box_m[3] > o.ego_box_m[2];
    for (int r = 0; r < rows_; ++r) {
      for (int c = 0; c < cols_; ++c) {
        const int i = r * cols_ + c;
        const double x = origin_x_ + (c + 0.5) * cs, y = origin_y_ + (r + 0.5) * cs;
        const bool in_ellipse = (x * x) / (rx * rx) + (y * y) / (ry * ry) <= 1.0;
        const bool in_ego = has_ego && x >= o.ego_box_m[0] && x <= o.ego_box_m[1] &&
                            y >= o.ego_box_m[2] && y <= o.ego_box_m[3];
        aoi_[i] = in_ellipse && !in_ego;
        classified_[i] = (x * x) / (mx * mx) + (y * y) / (my * my) <= 1.0 && !in_ego;
        const auto& sh = o.ego_shadow_m;
        shadow_[i] = aoi_[i] && x >= sh[0] && x <= sh[1] && y >= sh[2] && y <= sh[3] &&
                     sh[1] > sh[0] && sh[3] > sh[2];
        const double range = std::sqrt(x * x + y * y + o.camera_height_m * o.camera_height_m);
        range_[i] = static_cast<float>(range);
        dist_[i] = static_cast<float>(std::hypot(x, y));
        sigma_[i] = static_cast<float>(o.sigma_at(range));
        ring_[i] = static_cast<std::int32_t>((range - o.camera_height_m) / o.noise_ring_m);
        min_points_[i] = static_cast<float>(o.min_points_at(range));
        obstacle_points_[i] = static_cast<float>(o.obstacle_points_at(range));
      }
    }
    // The classified cells next to a cell beyond the grown ellipse (or off the grid).
    for (int r = 0; r < rows_; ++r)
      for (int c = 0; c < cols_; ++c) {
        if (!classified_[r * cols_ + c]) continue;
        bool edge = false;
        for (int dr = -1; dr <= 1 && !edge; ++dr)
          for (int dc = -1; dc <= 1 && !edge; ++dc) {
            const int nc = c + dc, nr = r + dr;
            if (nc < 0 || nr < 0 || nc >= cols_ || nr >= rows_) {
              edge = true;
              continue;
            }
            const double x = origin_x_ + (nc + 0.5) * cs, y = origin_y_ + (nr + 0.5) * cs;
            edge = (x * x) / (mx * mx) + (y * y) / (my * my) > 1.0;
          }
        edge_[r * cols_ + c] = edge;
      }
    // The angular bins each classified cell covers, seen from the cameras' ground point (0, 0).
    const double step = o.occlusion_step_deg * kDegToRad;
    const int bins = static_cast<int>(std::ceil(2 * std::numbers::pi / step));
    polar_.clear();
    unclassified_.clear();
    for (int i = 0; i < static_cast<int>(n); ++i) {
      if (!classified_[i]) unclassified_.push_back(i);
      if (!classified_[i]) continue;
      const Eigen::Vector2d c = cell_center(i);
      const double x = c.x(), y = c.y();
      const double centre = std::atan2(y, x);
      double lo = 0.0, hi = 0.0;  // the corners' angles relative to the centre's
      for (const double dx : {-0.5, 0.5})
        for (const double dy : {-0.5, 0.5}) {
          const double a = std::remainder(std::atan2(y + dy * cs, x + dx * cs) - centre,
                                          2 * std::numbers::pi);
          lo = std::min(lo, a);
          hi = std::max(hi, a);
        }
      const int b0 = static_cast<int>(std::floor((centre + lo) / step));
      const int b1 = static_cast<int>(std::floor((centre + hi) / step));
      polar_.push_back({i, ((b0 % bins) + bins) % bins, b1 - b0 + 1});
    }
    std::stable_sort(polar_.begin(), polar_.end(), [&](const PolarCell& a, const PolarCell& b) {
      return dist_[a.cell] < dist_[b.cell];
    });
    horizon_.assign(bins, 0.0f);
    int rings = 0;
    for (int i = 0; i < static_cast<int>(n); ++i) rings = std::max(rings, ring_[i] + 1);
    ring_rms_.resize(rings);
    ring_floor_rms_.resize(rings);
    ring_sigma_.assign(rings, 0.0f);
    configured_ = true;
  }
  options_ = o;
  std::fill(state_.begin(), state_.end(), CellState::kUnknown);
  // Empty cells start at -inf/+inf so that binning needs no first-point branch; classify() puts
  // the empty ones back to 0.
  CellStats empty;
  empty.min_z = std::numeric_limits<float>::infinity();
  empty.max_z = empty.max2_z = -std::numeric_limits<float>::infinity();
  std::fill(stats_.begin(), stats_.end(), empty);
  std::fill(above_.begin(), above_.end(), 0);
  std::fill(height_.begin(), height_.end(), 0.0f);
  ground_ = GroundModel{o.ground.seed_plane[0], o.ground.seed_plane[1], o.ground.seed_plane[2]};
}

void Dem::ScoringSet::assign(const std::vector<Candidate>& candidates, std::size_t stride) {
  x.clear();
  y.clear();
  z.clear();
  tol.clear();
  for (std::size_t k = 0; k < candidates.size(); k += stride) {
    x.push_back(candidates[k].x);
    y.push_back(candidates[k].y);
    z.push_back(candidates[k].z);
    tol.push_back(candidates[k].tol);
  }
}

namespace {

// Samples [begin, end) within their tolerance of z = a x + b y + c. The AVX2 loop does the same
// double operations four samples at a time, so both count the same.
[[gnu::always_inline]] inline int count_inliers(const double* x, const double* y, const double* z,
                                                const double* tol, std::size_t begin,
                                                std::size_t end, double a, double b, double c) {
  int count = 0;
  for (std::size_t k = begin; k < end; ++k)
    count += std::abs(z[k] - (a * x[k] + b * y[k] + c)) <= tol[k];
  return count;
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] int count_inliers_avx2(const double* x, const double* y, const double* z,
                                               const double* tol, std::size_t begin,
                                               std::size_t end, double a, double b, double c) {
  const __m256d va = _mm256_set1_pd(a), vb = _mm256_set1_pd(b), vc = _mm256_set1_pd(c);
  const __m256d magnitude = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  __m256i count = _mm256_setzero_si256();  // minus the inliers per lane (a true mask is -1)
  std::size_t k = begin;
  for (; k + 4 <= end; k += 4) {
    const __m256d ax = _mm256_mul_pd(va, _mm256_loadu_pd(x + k));
    const __m256d by = _mm256_mul_pd(vb, _mm256_loadu_pd(y + k));
    const __m256d plane = _mm256_add_pd(_mm256_add_pd(ax, by), vc);
    const __m256d r = _mm256_and_pd(_mm256_sub_pd(_mm256_loadu_pd(z + k), plane), magnitude);
    const __m256d in = _mm256_cmp_pd(r, _mm256_loadu_pd(tol + k), _CMP_LE_OQ);
    count = _mm256_sub_epi64(count, _mm256_castpd_si256(in));
  }
  alignas(32) std::int64_t lanes[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), count);
  return static_cast<int>(lanes[0] + lanes[1] + lanes[2] + lanes[3]) +
         count_inliers(x, y, z, tol, k, end, a, b, c);
}
#endif

}  // namespace

int Dem::ScoringSet::inliers(double a, double b, double c, int beat) const {
  // In blocks: once even every sample left would not lift the count above `beat`, the rest is
  // not counted (the caller only asks whether the count beats it).
  constexpr std::size_t kBlock = 256;
  const std::size_t n = x.size();
#if defined(__x86_64__)
  const bool avx2 = dem_simd() == DemSimd::kAvx2;
#endif
  int count = 0;
  for (std::size_t begin = 0; begin < n; begin += kBlock) {
    const std::size_t end = std::min(n, begin + kBlock);
#if defined(__x86_64__)
    if (avx2) {
      count += count_inliers_avx2(x.data(), y.data(), z.data(), tol.data(), begin, end, a, b, c);
    } else {
      count += count_inliers(x.data(), y.data(), z.data(), tol.data(), begin, end, a, b, c);
    }
#else
    count += count_inliers(x.data(), y.data(), z.data(), tol.data(), begin, end, a, b, c);
#endif
    if (count + static_cast<std::int64_t>(n - end) <= beat) break;
  }
  return count;
}

[[gnu::always_inline]] inline void Dem::fit_ground() {
  const GroundOptions& g = options_.ground;
  const GroundModel seed{g.seed_plane[0], g.seed_plane[1], g.seed_plane[2]};
  ground_ = seed;
  const double tan_tilt = std::tan(g.max_tilt_deg * kDegToRad);

  // Candidates: observed cells whose heights are flat (no walls or edges) and near the seed.
  candidates_.clear();
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {  // rows and columns: cell_center(i) would divide
      const int i = r * cols_ + c;
      const CellStats& s = stats_[i];
      if (!classified_[i] || s.count < min_points_[i]) continue;
      const float mean = s.sum_z / s.count;
      const float var = s.sum_zz / s.count - mean * mean;
      const float max_spread = static_cast<float>(g.max_cell_spread_m) + sigma_[i];
      if (var > max_spread * max_spread) continue;
      const Eigen::Vector2d p = cell_center(c, r);
      const double band = g.seed_band_m + dist_[i] * tan_tilt;
      if (std::abs(mean - seed.height_at(p.x(), p.y())) > band) continue;
      // A cell mean's noise shrinks with its point count.
      const float tol = static_cast<float>(g.inlier_m + 2.0 * sigma_[i] / std::sqrt(s.count));
      candidates_.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), mean, tol,
                             0.5f / tol});
    }
  }
  const std::size_t n = candidates_.size();
  if (n < static_cast<std::size_t>(g.min_cells)) return;

  auto acceptable = [&](double a, double b, double c) {
    const GroundModel m{a, b, c};
    return m.tilt_deg() <= g.max_tilt_deg + 1e-9 && std::abs(c - seed.c) <= g.max_offset_m;
  };

  // RANSAC, scored on a deterministic strided subset.
  const std::size_t stride = std::max<std::size_t>(1, n / static_cast<std::size_t>(g.max_samples));
  scoring_.assign(candidates_, stride);
  SplitMix64 rng{static_cast<std::uint64_t>(g.seed) * 0x2545F4914F6CDD1DULL + 1};
  int best_score = -1;
  Eigen::Vector3d best(seed.a, seed.b, seed.c);
  for (int it = 0; it < g.ransac_iterations; ++it) {
    const Candidate& p0 = candidates_[rng.below(n)];
    const Candidate& p1 = candidates_[rng.below(n)];
    const Candidate& p2 = candidates_[rng.below(n)];
    const double ux = p1.x - p0.x, uy = p1.y - p0.y, vx = p2.x - p0.x, vy = p2.y - p0.y;
    const double det = ux * vy - uy * vx;  // twice the triangle's area
    if (std::abs(det) < 1.0) continue;      // nearly collinear samples give unstable tilts
    const double dz1 = p1.z - p0.z, dz2 = p2.z - p0.z;
    const double a = (dz1 * vy - dz2 * uy) / det;
    const double b = (ux * dz2 - vx * dz1) / det;
    const double c = p0.z - a * p0.x - b * p0.y;
    if (!acceptable(a, b, c)) continue;
    const int score = scoring_.inliers(a, b, c, best_score);
    if (score > best_score) {
      best_score = score;
      best = {a, b, c};
    }
  }
  // The seed competes too: on a flat floor with few samples it is often as good as any.
  {
    const int score = scoring_.inliers(seed.a, seed.b, seed.c, best_score);
    if (score > best_score) {
      best_score = score;
      best = {seed.a, seed.b, seed.c};
    }
  }

  // IRLS refinement with Tukey weights (scale: each candidate's tolerance), on a strided subset
  // of at most about 4 * max_samples candidates.
  const std::size_t irls_stride =
      std::max<std::size_t>(1, n / (4 * static_cast<std::size_t>(g.max_samples)));
  for (int it = 0; it <= g.irls_iterations; ++it) {
    // Normal equations of the weighted plane fit, accumulated in registers: the nine sums in
    // pairs, two lanes an operation, each sum in the same order as one at a time.
    using Pair = Eigen::Array2d;
    Pair s_xx_xy = Pair::Zero(), s_x_y = Pair::Zero(), s_xz_yz = Pair::Zero(), s_yy_z = Pair::Zero();
    double sw = 0;
    for (std::size_t k = 0; k < n; k += irls_stride) {
      const Candidate& q = candidates_[k];
      const double x = q.x, y = q.y, z = q.z;
      const double u = (z - (best[0] * x + best[1] * y + best[2])) * q.inv_2tol;
      if (std::abs(u) >= 1.0) continue;
      const double w = (1.0 - u * u) * (1.0 - u * u) * (4.0 * q.inv_2tol * q.inv_2tol);
      const Pair xy(x, y), wxy = w * xy;
      s_xx_xy += wxy.x() * xy;                     // w x x, w x y
      s_x_y += wxy;                                // w x, w y
      s_xz_yz += wxy * z;                          // w x z, w y z
      s_yy_z += Pair(wxy.y(), w) * Pair(y, z);     // w y y, w z
      sw += w;
    }
    if (sw <= 0.0) break;
    const double sxx = s_xx_xy[0], sxy = s_xx_xy[1], sx = s_x_y[0], sy = s_x_y[1];
    const double sxz = s_xz_yz[0], syz = s_xz_yz[1], syy = s_yy_z[0], sz = s_yy_z[1];
    Eigen::Matrix3d ata;
    ata << sxx, sxy, sx, sxy, syy, sy, sx, sy, sw;
    const Eigen::Vector3d sol = ata.ldlt().solve(Eigen::Vector3d(sxz, syz, sz));
    if (!sol.allFinite() || !acceptable(sol[0], sol[1], sol[2])) break;
    best = sol;
  }

  int inliers = 0;
  double sq = 0.0;
  for (const Candidate& q : candidates_) {
    const double r = q.z - (best[0] * q.x + best[1] * q.y + best[2]);
    if (std::abs(r) <= q.tol) {
      ++inliers;
      sq += r * r;
    }
  }
  if (inliers < g.min_cells) return;
  ground_ = GroundModel{best[0], best[1], best[2], true, inliers,
                        std::sqrt(sq / std::max(1, inliers))};
}

[[gnu::always_inline]] inline void Dem::ground_heights() {
  ground_z_.resize(num_cells());
  for (int r = 0; r < rows_; ++r) {
    const double y = origin_y_ + (r + 0.5) * cell_size();
    for (int c = 0; c < cols_; ++c)
      ground_z_[r * cols_ + c] = ground_.height_at(origin_x_ + (c + 0.5) * cell_size(), y);
  }
}

[[gnu::always_inline]] inline void Dem::measure_noise() {
  std::copy(sigma_.begin(), sigma_.end(), frame_sigma_.begin());
  if (!options_.measure_noise) {
    std::fill(ring_sigma_.begin(), ring_sigma_.end(), 0.0f);
    return;
  }
  for (auto& r : ring_rms_) r.clear();
  for (auto& r : ring_floor_rms_) r.clear();
  const float max_mean = options_.noise_max_mean_m > 0
                             ? static_cast<float>(options_.noise_max_mean_m)
                             : std::numeric_limits<float>::infinity();
  for (int i = 0; i < num_cells(); ++i) {
    const CellStats& s = stats_[i];
    // The area only: the context margin is mostly racks and walls seen from the aisle.
    if (!aoi_[i] || s.count < 2) continue;
    const float g = static_cast<float>(ground_z_[i]);
    // Mean squared height about the ground: E[z^2] - 2 g E[z] + g^2.
    const float ms = (s.sum_zz - 2.0f * g * s.sum_z) / s.count + g * g;
    const float rms = std::sqrt(std::max(0.0f, ms));
    ring_rms_[ring_[i]].push_back(rms);
    // Floor-like cells apart: an object's cells are no sample of the floor's noise.
    if (std::abs(s.sum_z / s.count - g) <= max_mean) ring_floor_rms_[ring_[i]].push_back(rms);
  }
  constexpr std::size_t kMinCells = 30;  // fewer: the ring's median says little
  for (std::size_t k = 0; k < ring_rms_.size(); ++k) {
    // Objects filling most of the ring: their spread is no noise, the floor-like cells measure it.
    std::vector<float>& v = double(ring_floor_rms_[k].size()) >=
                                    options_.noise_min_floor_fraction * double(ring_rms_[k].size())
                                ? ring_rms_[k]
                                : ring_floor_rms_[k];
    ring_sigma_[k] = 0.0f;
    if (v.size() < kMinCells) continue;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    ring_sigma_[k] = v[v.size() / 2];
  }
  if (options_.noise_nondecreasing)
    for (std::size_t k = 1; k < ring_sigma_.size(); ++k)
      ring_sigma_[k] = std::max(ring_sigma_[k], ring_sigma_[k - 1]);
  for (int i = 0; i < num_cells(); ++i)
    frame_sigma_[i] = std::max(sigma_[i], ring_sigma_[ring_[i]]);
}

[[gnu::always_inline]] inline void Dem::count_neighbors(const std::vector<std::uint8_t>& mask,
                                                       std::vector<std::uint8_t>& counts) {
  // Sums of three along each row, then of three such rows, less the cell itself: a few byte
  // operations a cell that vectorise (testing each cell's 8 neighbours in turn does not). The
  // row sums have a zero row above and below the grid.
  const int cols = cols_, rows = rows_;
  row_sums_.assign(static_cast<std::size_t>(rows + 2) * cols, 0);
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* m = mask.data() + r * cols;
    std::uint8_t* h = row_sums_.data() + (r + 1) * cols;
    h[0] = m[0] + m[1];
    for (int c = 1; c + 1 < cols; ++c) h[c] = m[c - 1] + m[c] + m[c + 1];
    h[cols - 1] = m[cols - 2] + m[cols - 1];
  }
  counts.resize(mask.size());
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* up = row_sums_.data() + r * cols;
    const std::uint8_t* m = mask.data() + r * cols;
    std::uint8_t* out = counts.data() + r * cols;
    for (int c = 0; c < cols; ++c) out[c] = up[c] + up[c + cols] + up[c + 2 * cols] - m[c];
  }
}

[[gnu::always_inline]] inline void Dem::count_neighbors(CellState state,
                                                       std::vector<std::uint8_t>& counts) {
  const std::size_t n = state_.size();
  mask_.resize(n);
  // Through pointers: a byte store may alias anything, and would reload the vectors' ends.
  const CellState* in = state_.data();
  std::uint8_t* mask = mask_.data();
  for (std::size_t i = 0; i < n; ++i) mask[i] = in[i] == state;
  count_neighbors(mask_, counts);
}

[[gnu::always_inline]] inline void Dem::remove_occluded() {
  // Tops as slopes of the line of sight from the cameras, (height - H) / distance: a cell is seen
  // when its top (plus the margin) rises above the steepest nearer obstacle top in one of its bins.
  const float h_cam = static_cast<float>(options_.camera_height_m);
  const float margin = static_cast<float>(options_.occlusion_margin_m);
  const int bins = static_cast<int>(horizon_.size());
  std::fill(horizon_.begin(), horizon_.end(), -std::numeric_limits<float>::infinity());
  for (const PolarCell& p : polar_) {
    if (state_[p.cell] != CellState::kObstacle) continue;
    const float d = std::max(dist_[p.cell], 1e-3f);
    const float top = height_[p.cell];
    // The cell's bins as two runs, up to the end of the horizon and on from its start: no
    // division a bin.
    const int end = std::min(p.bin + p.bins, bins), wrapped = p.bin + p.bins - end;
    float lowest = std::numeric_limits<float>::infinity();
    for (int b = p.bin; b < end; ++b) lowest = std::min(lowest, horizon_[b]);
    for (int b = 0; b < wrapped; ++b) lowest = std::min(lowest, horizon_[b]);
    if ((top + margin - h_cam) / d < lowest) {
      state_[p.cell] = CellState::kUnknown;  // hidden: no evidence either way
      continue;
    }
    slack_[p.cell] = top - (h_cam + lowest * d);
    const float slope = (top - h_cam) / d;
    for (int b = p.bin; b < end; ++b) horizon_[b] = std::max(horizon_[b], slope);
    for (int b = 0; b < wrapped; ++b) horizon_[b] = std::max(horizon_[b], slope);
  }
}

void Dem::pooled_low_obstacles() {
  const DemOptions& o = options_;
  const int w = cols_ + 1, r = o.pool_radius_cells;
  const std::size_t size = std::size_t(w) * std::size_t(rows_ + 1);
  pool_h_.assign(size, 0.0);
  pool_n_.assign(size, 0.0);
  pool_obstacles_.assign(size, 0.0);
  // Integral images over the observed cells that are not obstacles yet: the sum of their points'
  // heights above the ground without each cell's highest point, and the number of those points;
  // and the number of obstacle cells.
  for (int row = 0; row < rows_; ++row) {
    double h_run = 0, n_run = 0, o_run = 0;
    for (int col = 0; col < cols_; ++col) {
      const int i = index(col, row);
      const CellStats& s = stats_[i];
      if (state_[i] == CellState::kObstacle) {
        o_run += 1;
      } else if (classified_[i] && s.count >= 3) {
        h_run += double(s.sum_z - s.max_z) - double(s.count - 1) * ground_z_[i];
        n_run += double(s.count - 1);
      }
      const std::size_t at = std::size_t(row + 1) * w + std::size_t(col + 1);
      pool_h_[at] = pool_h_[at - w] + h_run;
      pool_n_[at] = pool_n_[at - w] + n_run;
      pool_obstacles_[at] = pool_obstacles_[at - w] + o_run;
    }
  }
  revert_.clear();
  for (int row = 0; row < rows_; ++row) {
    const int r0 = std::max(0, row - r), r1 = std::min(rows_, row + r + 1);
    for (int col = 0; col < cols_; ++col) {
      const int i = index(col, row);
      const CellStats& s = stats_[i];
      if (!classified_[i] || state_[i] == CellState::kObstacle || s.count < 3 ||
          s.count < min_points_[i])
        continue;
      const double own = (double(s.sum_z - s.max_z) - double(s.count - 1) * ground_z_[i]) /
                         double(s.count - 1);
      if (own <= o.pool_height_m) continue;
      const int c0 = std::max(0, col - r), c1 = std::min(cols_, col + r + 1);
      const auto box = [&](const std::vector<double>& t) {
        return t[std::size_t(r1) * w + c1] - t[std::size_t(r0) * w + c1] -
               t[std::size_t(r1) * w + c0] + t[std::size_t(r0) * w + c0];
      };
      const double n = box(pool_n_);
      if (n < 3 || box(pool_obstacles_) > 0) continue;
      if (box(pool_h_) / n > o.pool_height_m + o.pool_sigmas * frame_sigma_[i] / std::sqrt(n))
        revert_.push_back(i);
    }
  }
  for (const int i : revert_) state_[i] = CellState::kObstacle;
}

[[gnu::always_inline]] inline void Dem::classify() {
  const DemOptions& o = options_;
  for (int i = 0; i < num_cells(); ++i) {
    CellStats& s = stats_[i];
    s.above = above_[i];
    if (s.count < 2) s.max2_z = s.max_z;
    if (s.count == 0) s.min_z = s.max_z = s.max2_z = 0.0f;
    if (!classified_[i] || s.count == 0) continue;
    const float g = static_cast<float>(ground_z_[i]);
    height_[i] = std::max(0.0f, (s.count >= 3 ? s.max2_z : s.max_z) - g);
    bool obstacle = s.above >= obstacle_points_[i] && s.above >= o.obstacle_min_fraction * s.count;
    if (!obstacle && o.mean_sigmas > 0 && s.count >= 3 && s.count >= min_points_[i]) {
      const float rest = static_cast<float>(s.count - 1);
      const float trimmed_mean = (s.sum_z - s.max_z) / rest - g;
      obstacle = trimmed_mean > o.obstacle_height_m + o.mean_sigmas * frame_sigma_[i] / std::sqrt(rest);
    }
    if (obstacle) {
      state_[i] = CellState::kObstacle;
    } else if (s.count >= min_points_[i]) {
      state_[i] = CellState::kGround;
    }
  }
  if (o.pool_radius_cells > 0) pooled_low_obstacles();
  const int n = num_cells();
  const std::uint8_t kObstacleByte = static_cast<std::uint8_t>(CellState::kObstacle);
  const std::uint8_t kUnknownByte = static_cast<std::uint8_t>(CellState::kUnknown);
  auto obstacles_at = [&](int i) { return bytes_equal(load8(state_.data() + i), kObstacleByte); };
  // Isolated obstacle cells are stereo noise; decide all first so the order does not matter.
  if (o.min_obstacle_neighbors > 0) {
    count_neighbors(CellState::kObstacle, obstacle_count_);
    revert_.clear();
    for_each_flagged(0, n, obstacles_at, [&](int i) {
      if (state_[i] == CellState::kObstacle && obstacle_count_[i] < o.min_obstacle_neighbors)
        revert_.push_back(i);
    });
    for (const int i : revert_)
      state_[i] = stats_[i].count >= min_points_[i] ? CellState::kGround : CellState::kUnknown;
  }
  slack_.assign(state_.size(), std::numeric_limits<float>::quiet_NaN());
  if (o.occlusion_check) remove_occluded();
  // Holes inside objects (cells no ray hit) take the state and height of their neighbours.
  if (o.fill_min_neighbors > 0) {
    count_neighbors(CellState::kObstacle, obstacle_count_);
    revert_.clear();
    const unsigned fill_min = static_cast<unsigned>(o.fill_min_neighbors);
    for (int r = 1; r + 1 < rows_; ++r)
      for_each_flagged(
          r * cols_ + 1, (r + 1) * cols_ - 1,
          [&](int i) { return bytes_at_least(load8(obstacle_count_.data() + i), fill_min); },
          [&](int i) {
            if (classified_[i] && state_[i] == CellState::kUnknown &&
                obstacle_count_[i] >= o.fill_min_neighbors)
              revert_.push_back(i);
          });
    for (const int i : revert_) {
      float h = height_[i];
      for (const int d : {-cols_ - 1, -cols_, -cols_ + 1, -1, 1, cols_ - 1, cols_, cols_ + 1})
        if (state_[i + d] == CellState::kObstacle) h = std::max(h, height_[i + d]);
      height_[i] = h;
    }
    for (const int i : revert_) state_[i] = CellState::kObstacle;
  }
  if (o.open_min_neighbors > 0) {
    count_neighbors(CellState::kObstacle, obstacle_count_);
    core_.resize(n);
    {
      // Through pointers, as in count_neighbors: the loop vectorises.
      const CellState* state = state_.data();
      const std::uint8_t* count = obstacle_count_.data();
      std::uint8_t* core = core_.data();
      const std::uint8_t open_min = static_cast<std::uint8_t>(o.open_min_neighbors);
      for (int i = 0; i < n; ++i)
        core[i] = (state[i] == CellState::kObstacle) & (count[i] >= open_min);
    }
    count_neighbors(core_, core_count_);
    revert_.clear();
    for_each_flagged(0, n, obstacles_at, [&](int i) {
      if (state_[i] != CellState::kObstacle || frame_sigma_[i] <= o.open_min_sigma_m) return;
      if (!core_[i] && core_count_[i] == 0) revert_.push_back(i);  // no core within one cell
    });
    for (const int i : revert_)
      state_[i] = stats_[i].count >= min_points_[i] ? CellState::kGround : CellState::kUnknown;
  }
  if (o.ground_fill_min_neighbors > 0) {
    count_neighbors(CellState::kObstacle, obstacle_count_);
    count_neighbors(CellState::kGround, ground_count_);
    revert_.clear();
    const unsigned ground_min = static_cast<unsigned>(o.ground_fill_min_neighbors);
    for (int r = 1; r + 1 < rows_; ++r)
      for_each_flagged(
          r * cols_ + 1, (r + 1) * cols_ - 1,
          [&](int i) {
            return bytes_equal(load8(state_.data() + i), kUnknownByte) &
                   bytes_at_least(load8(ground_count_.data() + i), ground_min) &
                   bytes_equal(load8(obstacle_count_.data() + i), 0);
          },
          [&](int i) {
            if (classified_[i] && state_[i] == CellState::kUnknown &&
                ground_count_[i] >= o.ground_fill_min_neighbors && obstacle_count_[i] == 0)
              revert_.push_back(i);
          });
    for (const int i : revert_) state_[i] = CellState::kGround;
  }
}

// The stages after the binning, each frame's work over the cells. Compiled twice: for the
// baseline, and for AVX2 (the byte loops vectorise twice as wide, and the three-operand encoding
// spares register copies); no FMA either way, so both compute the same.
[[gnu::always_inline]] inline void Dem::finish(const Binned* binned, std::size_t np) {
  fit_ground();
  ground_heights();
  measure_noise();

  // Per-cell absolute thresholds, then pass 2 counts the obstacle points.
  // A NaN threshold counts nothing, and is no minimum.
  float* thr = point_threshold_.data();
  float thr_min = std::numeric_limits<float>::infinity();
  for (int i = 0; i < num_cells(); ++i) {
    const float t = static_cast<float>(ground_z_[i] + obstacle_margin(i));
    threshold_[i] = t;
    if (!classified_[i]) continue;
    thr[i] = t;
    if (t < thr_min) thr_min = t;
  }
  count_above(binned, np, thr, thr_min, above_.data());

  classify();
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] void Dem::finish_avx2(const Binned* binned, std::size_t np) {
  finish(binned, np);
}
#endif

void build_dem(const PointCloud& cloud, const DemOptions& options, Dem& out) {
  out.reset(options);
  const DemOptions& o = out.options_;
  const Dem::CellLocator grid = out.cell_locator();
  const float sa = static_cast<float>(o.ground.seed_plane[0]);
  const float sb = static_cast<float>(o.ground.seed_plane[1]);
  const float sc = static_cast<float>(o.ground.seed_plane[2]);
  const float zmin = static_cast<float>(o.min_z_m), zmax = static_cast<float>(o.max_z_m);

  // Pass 1: one sweep over the cloud into the preallocated grid. The locator writes every point's
  // (cell, z) (four at a time), then the cells' statistics are gathered; the pairs are kept for
  // the second pass, which needs the ground first. (Summing runs of points
  // that share a cell in registers was tried: the cell-change branch mispredicts and it is
  // slower.) The cloud is cut into a fixed number of parts binned in parallel into their own
  // grids and merged in order, so the sums do not depend on the number of threads.
  const std::size_t np = cloud.points.size();
  const int parts = static_cast<int>(
      std::clamp<std::size_t>(np / kMinPointsPerPart, 1, static_cast<std::size_t>(o.bin_parts)));
  if (out.binned_.size() < np) out.binned_.resize(np);
  if (static_cast<int>(out.part_stats_.size()) < parts - 1) out.part_stats_.resize(parts - 1);
  const CellStats empty = out.stats_[0];  // reset() left every cell empty
  for (int k = 1; k < parts; ++k) out.part_stats_[k - 1].assign(out.stats_.size(), empty);
  Dem::Binned* binned = out.binned_.data();
  const CloudPoint* pts = cloud.points.data();
  const PointLocator locator{grid.ox, grid.oy, grid.inv_cell, grid.fcols, grid.frows, sa, sb, sc,
                             zmin, zmax, grid.cols, out.num_cells()};
  auto bin_part = [&](int k) {
    const std::size_t begin = np * k / parts, end = np * (k + 1) / parts;
    CellStats* stats = k == 0 ? out.stats_.data() : out.part_stats_[k - 1].data();
    bin_points(locator, pts + begin, end - begin, binned + begin, stats);
  };
  if (parts == 1) {
    bin_part(0);
  } else {
    // One captured reference keeps the std::function in its small buffer (no allocation).
    ThreadPool::shared().parallel_for(
        0, parts, [&bin_part](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) bin_part(static_cast<int>(k));
        },
        parts);
    CellStats* stats = out.stats_.data();
    for (int k = 1; k < parts; ++k) {
      const CellStats* ps = out.part_stats_[k - 1].data();
      for (int i = 0; i < out.num_cells(); ++i) {
        const CellStats& q = ps[i];
        if (q.count == 0) continue;
        CellStats& s = stats[i];
        s.count += q.count;
        s.sum_z += q.sum_z;
        s.sum_zz += q.sum_zz;
        s.max2_z = std::max(std::max(s.max2_z, q.max2_z), std::min(s.max_z, q.max_z));
        s.max_z = std::max(s.max_z, q.max_z);
        s.min_z = std::min(s.min_z, q.min_z);
      }
    }
  }

  for (const std::int32_t i : out.unclassified_) out.stats_[i] = empty;

#if defined(__x86_64__)
  if (dem_simd() == DemSimd::kAvx2) return out.finish_avx2(out.binned_.data(), np);
#endif
  out.finish(out.binned_.data(), np);
}

}  // namespace omni
