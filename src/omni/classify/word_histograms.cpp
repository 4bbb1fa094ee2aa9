#include "omni/classify/word_histograms.hpp"

#include <algorithm>
#include <cstddef>

namespace omni {

void word_histograms(const std::uint16_t* words, int cols, int rows, int num_words, float* out,
                     int* counts) {
  const int K = num_words;
  std::fill(counts, counts + 16 * K, 0);
  int cell_n[16] = {};
  for (int j = 0; j < rows; ++j) {
    const int cy = std::min(3, 4 * j / std::max(rows, 1));
    const std::uint16_t* w = words + std::size_t(j) * std::size_t(cols);
    for (int i = 0; i < cols; ++i) {
      const int cell = cy * 4 + std::min(3, 4 * i / cols);
      ++counts[cell * K + w[i]];
      ++cell_n[cell];
    }
  }
  // Region r covers 4x4 cells [r0, r1) x [c0, c1).
  struct Region {
    int r0, r1, c0, c1;
  };
  static constexpr Region kRegions[9] = {{0, 4, 0, 4}, {0, 4, 0, 2}, {0, 4, 2, 4},
                                         {0, 2, 0, 4}, {2, 4, 0, 4}, {0, 2, 0, 2},
                                         {0, 2, 2, 4}, {2, 4, 0, 2}, {2, 4, 2, 4}};
  for (int r = 0; r < 9; ++r) {
    float* o = out + std::size_t(r) * std::size_t(K);
    std::fill(o, o + K, 0.0F);
    int n = 0;
    for (int cy = kRegions[r].r0; cy < kRegions[r].r1; ++cy)
      for (int cx = kRegions[r].c0; cx < kRegions[r].c1; ++cx) {
        const int* c = counts + (cy * 4 + cx) * K;
        for (int k = 0; k < K; ++k) o[k] += float(c[k]);
        n += cell_n[cy * 4 + cx];
      }
    const float inv = n > 0 ? 1.0F / float(n) : 0.0F;
    for (int k = 0; k < K; ++k) o[k] *= inv;
  }
  for (int cell = 0; cell < 16; ++cell) {
    float* o = out + std::size_t(9 + cell) * std::size_t(K);
    const float inv = cell_n[cell] > 0 ? 1.0F / float(cell_n[cell]) : 0.0F;
    for (int k = 0; k < K; ++k) o[k] = float(counts[cell * K + k]) * inv;
  }
}

}  // namespace omni
