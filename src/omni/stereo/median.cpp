#include "omni/stereo/median.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#if defined(__SSE2__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define OMNI_MEDIAN_SIMD 1
#else
#define OMNI_MEDIAN_SIMD 0
#endif

#include "omni/core/error.hpp"

namespace omni {

namespace {

// One compare-exchange of a min/max network: wire a gets min(a, b), wire b max(a, b); only the
// halves that the median depends on are kept.
enum Keep : std::uint8_t { kMin = 1, kMax = 2, kBoth = 3 };
struct Exchange {
  std::uint8_t a, b;
  Keep keep;
};

// Sorts the K entries of a column, ascending (optimal networks: 3 and 9 exchanges).
constexpr std::array<Exchange, 3> kSortColumn3{{{0, 1, kBoth}, {1, 2, kBoth}, {0, 1, kBoth}}};
constexpr std::array<Exchange, 9> kSortColumn5{{{0, 1, kBoth},
                                                {3, 4, kBoth},
                                                {2, 4, kBoth},
                                                {2, 3, kBoth},
                                                {0, 3, kBoth},
                                                {0, 2, kBoth},
                                                {1, 4, kBoth},
                                                {1, 3, kBoth},
                                                {1, 2, kBoth}}};

// The median of a window whose K columns are sorted; wire i * K + j = rank i of column j, the
// median ends on wire (K * K - 1) / 2. Sorting the rows of a column-sorted matrix keeps its
// columns sorted, and then entry (i, j) has at least (i + 1)(j + 1) - 1 entries below it and
// (K - i)(K - j) - 1 above: only 13 entries (3 for 3x3) can be the median; of the others, as
// many lie surely below it as surely above it, so the window's median is the median of those 13.
// The networks: row sorts, then Batcher's odd-even merge sort of those
// candidates, with every exchange whose inputs are always in order dropped and every output the
// median does not depend on pruned (checked on all 2^25 (2^9) 0-1 windows: by the 0-1 principle
// the network then selects the median of any window; Median.SameAsOpenCv* checks it on data).
constexpr std::array<Exchange, 11> kMedian3{{
    {0, 1, kMax},
    {1, 2, kMax},
    {3, 4, kBoth},
    {4, 5, kMin},
    {3, 4, kMax},
    {6, 7, kBoth},
    {7, 8, kMin},
    {6, 7, kMin},
    {2, 4, kBoth},
    {2, 6, kMax},
    {4, 6, kMin},
}};
constexpr std::array<Exchange, 70> kMedian5{{
    {0, 1, kBoth},   {3, 4, kBoth},   {2, 4, kBoth},   {2, 3, kMax},    {0, 3, kMax},
    {1, 4, kBoth},   {1, 3, kMax},    {5, 6, kBoth},   {8, 9, kBoth},   {7, 9, kBoth},
    {7, 8, kBoth},   {5, 8, kBoth},   {5, 7, kMax},    {6, 9, kBoth},   {6, 8, kBoth},
    {6, 7, kMax},    {10, 11, kBoth}, {13, 14, kBoth}, {12, 14, kBoth}, {12, 13, kBoth},
    {10, 13, kBoth}, {10, 12, kMax},  {11, 14, kMin},  {11, 13, kBoth}, {11, 12, kBoth},
    {15, 16, kBoth}, {18, 19, kBoth}, {17, 19, kBoth}, {17, 18, kBoth}, {15, 18, kBoth},
    {15, 17, kBoth}, {16, 19, kMin},  {16, 18, kMin},  {16, 17, kBoth}, {20, 21, kBoth},
    {23, 24, kBoth}, {22, 24, kBoth}, {22, 23, kBoth}, {20, 23, kBoth}, {20, 22, kBoth},
    {21, 24, kMin},  {21, 23, kMin},  {21, 22, kMin},  {9, 11, kBoth},  {17, 20, kBoth},
    {3, 7, kBoth},   {4, 8, kBoth},   {11, 13, kMin},  {4, 7, kBoth},   {11, 12, kBoth},
    {16, 17, kBoth}, {3, 9, kBoth},   {4, 11, kBoth},  {7, 9, kBoth},   {8, 11, kBoth},
    {4, 7, kBoth},   {8, 9, kBoth},   {11, 12, kBoth}, {20, 21, kBoth}, {3, 15, kMax},
    {4, 16, kMax},   {7, 17, kMax},   {8, 20, kMin},   {9, 21, kMin},   {9, 15, kMax},
    {11, 16, kMin},  {12, 17, kMin},  {8, 11, kMax},   {12, 15, kMin},  {11, 12, kMax},
}};

using RowFn = void (*)(const float* const*, float* const*, int, float*);

#if OMNI_MEDIAN_SIMD
namespace sse {  // SSE2 (in the x86-64-v2 baseline): 4 lanes
struct Vec {
  using V = __m128;
  static constexpr int kLanes = 4;
  static V load(const float* p) { return _mm_loadu_ps(p); }
  static void store(float* p, V v) { _mm_storeu_ps(p, v); }
  static V min(V a, V b) { return _mm_min_ps(a, b); }
  static V max(V a, V b) { return _mm_max_ps(a, b); }
};
#include "omni/stereo/median_kernels.inl"
}  // namespace sse

// AVX2, picked at run time (the rest of the binary stays x86-64-v2): 8 lanes.
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
struct Vec {
  using V = __m256;
  static constexpr int kLanes = 8;
  static V load(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, V v) { _mm256_storeu_ps(p, v); }
  static V min(V a, V b) { return _mm256_min_ps(a, b); }
  static V max(V a, V b) { return _mm256_max_ps(a, b); }
};
#include "omni/stereo/median_kernels.inl"
}  // namespace avx2
#pragma GCC pop_options

RowFn row_kernel(int ksize) {
  static const bool use_avx2 = __builtin_cpu_supports("avx2");
  if (use_avx2) return ksize == 3 ? avx2::median3_row : avx2::median5_row;
  return ksize == 3 ? sse::median3_row : sse::median5_row;
}
#else
namespace scalar {  // Vec = Scalar (median_kernels.inl)
#include "omni/stereo/median_kernels.inl"
}  // namespace scalar
RowFn row_kernel(int ksize) { return ksize == 3 ? scalar::median3_row : scalar::median5_row; }
#endif

}  // namespace

void median_blur_rows(const cv::Mat& in, cv::Mat& out, int ksize, int y0, int y1) {
  OMNI_CHECK(in.type() == CV_32FC1) << "median of a CV_32FC1 image";
  OMNI_CHECK(ksize == 3 || ksize == 5) << "median size " << ksize;
  OMNI_CHECK(0 <= y0 && y0 <= y1 && y1 <= in.rows) << "rows " << y0 << ".." << y1;
  if (out.size() != in.size() || out.type() != CV_32FC1) out.create(in.size(), CV_32FC1);
  const int W = in.cols, r = ksize / 2;
  // Per thread and kept: row ranges of one image run in parallel, and this runs every frame.
  thread_local std::vector<float> scratch;
  scratch.resize(std::size_t(ksize) * std::size_t(W + 2 * r));
  float* cols[5];
  for (int i = 0; i < ksize; ++i) cols[i] = scratch.data() + std::size_t(i) * (W + 2 * r);
  const RowFn row = row_kernel(ksize);
  const float* rows[5];
  for (int y = y0; y < y1; ++y) {
    for (int k = 0; k < ksize; ++k) rows[k] = in.ptr<float>(std::clamp(y - r + k, 0, in.rows - 1));
    row(rows, cols, W, out.ptr<float>(y));
  }
}

}  // namespace omni
