// Median filter row kernels, written once over a vector policy Vec and compiled once per
// instruction set by median.cpp (the baseline and AVX2 under `#pragma GCC target`). Included
// inside a namespace that defines Vec: V, kLanes, load, store, min, max (no NaN here, so
// minps/maxps are exact), after the Exchange networks; without SIMD, Vec is Scalar below.

// The scalar policy, for the columns after the last full vector.
struct Scalar {
  using V = float;
  static constexpr int kLanes = 1;
  static V load(const float* p) { return *p; }
  static void store(float* p, V v) { *p = v; }
  static V min(V a, V b) { return std::min(a, b); }
  static V max(V a, V b) { return std::max(a, b); }
};
#if !OMNI_MEDIAN_SIMD
using Vec = Scalar;
#endif

template <class P, std::size_t N>
[[gnu::always_inline]] inline void apply(const std::array<Exchange, N>& net, typename P::V* w) {
#pragma GCC unroll 128
  for (std::size_t i = 0; i < N; ++i) {
    const auto lo = P::min(w[net[i].a], w[net[i].b]), hi = P::max(w[net[i].a], w[net[i].b]);
    if (net[i].keep & kMin) w[net[i].a] = lo;
    if (net[i].keep & kMax) w[net[i].b] = hi;
  }
}

// Sorted columns of one padded row, x in [x, W) in steps of P::kLanes: cols[i][r + x] = rank i
// of column x of rows[0..K).
template <class P, int K, std::size_t N>
[[gnu::always_inline]] inline int sort_columns(const float* const* rows, float* const* cols, int x,
                                               int W, const std::array<Exchange, N>& net) {
  for (; x + P::kLanes <= W; x += P::kLanes) {
    typename P::V w[K];
    for (int k = 0; k < K; ++k) w[k] = P::load(rows[k] + x);
    apply<P>(net, w);
    for (int i = 0; i < K; ++i) P::store(cols[i] + K / 2 + x, w[i]);
  }
  return x;
}

// Medians of one row from its sorted columns, x in [x, W) in steps of P::kLanes; wire i * K + j
// = rank i of column x - K / 2 + j.
template <class P, int K, std::size_t N>
[[gnu::always_inline]] inline int medians(const float* const* cols, int x, int W,
                                          const std::array<Exchange, N>& net, float* out) {
  for (; x + P::kLanes <= W; x += P::kLanes) {
    typename P::V w[K * K];
    for (int i = 0; i < K; ++i)
      for (int j = 0; j < K; ++j) w[i * K + j] = P::load(cols[i] + x + j);
    apply<P>(net, w);
    P::store(out + x, w[(K * K - 1) / 2]);
  }
  return x;
}

// One output row with the vector policy P. rows[k]: the K input rows around it (replicated at
// the image's top and bottom); cols[i]: scratch of W + K - 1 floats.
template <class P, int K, std::size_t NS, std::size_t NM>
[[gnu::always_inline]] inline void median_row(const float* const* rows, float* const* cols, int W,
                                              const std::array<Exchange, NS>& sort_column,
                                              const std::array<Exchange, NM>& median, float* out) {
  constexpr int r = K / 2;
  sort_columns<Scalar, K>(rows, cols, sort_columns<P, K>(rows, cols, 0, W, sort_column), W,
                          sort_column);
  for (int i = 0; i < K; ++i)  // replicated borders: the padding repeats the border columns
    for (int p = 0; p < r; ++p) {
      cols[i][p] = cols[i][r];
      cols[i][r + W + p] = cols[i][r + W - 1];
    }
  medians<Scalar, K>(cols, medians<P, K>(cols, 0, W, median, out), W, median, out);
}

void median3_row(const float* const* rows, float* const* cols, int W, float* out) {
  median_row<Vec, 3>(rows, cols, W, kSortColumn3, kMedian3, out);
}
void median5_row(const float* const* rows, float* const* cols, int W, float* out) {
  median_row<Vec, 5>(rows, cols, W, kSortColumn5, kMedian5, out);
}
