#pragma once
// Histograms of visual words over the paper's 25 image regions (section V.A, Fig. 8): the five
// partitionings 1x1, 1x2, 2x1, 2x2 and 4x4 (rows x columns) of the descriptor grid, K words each,
// 25 K features (2500 for K = 100).
//
// Feature layout: feature = region * K + word. Regions in order: 1x1 (0); 1x2, the left then the
// right half (1, 2); 2x1, the top then the bottom half (3, 4); 2x2 row-major (5-8); 4x4 row-major
// (9-24). Grid position (i, j) of a cols x rows grid falls in column min(3, 4 i / cols) of the
// 4x4 partition (row likewise); the coarser partitions are unions of 4x4 cells, so a halving
// boundary is the 4x4 one. Each region's histogram is divided by the number of positions in it
// (word frequencies: the features do not depend on the image's size); an empty region is 0.
//
// The fine 4x4 histograms are counted once per position and the 9 coarser ones summed from them
// (a 2D integral histogram over the 4x4 cells): one increment per position instead of five.
#include <cstdint>

namespace omni {

inline constexpr int kWordRegions = 25;

// words: cols x rows word indices (row-major, each < num_words); out: 25 * num_words floats.
// counts: scratch of 16 * num_words ints. No allocation.
void word_histograms(const std::uint16_t* words, int cols, int rows, int num_words, float* out,
                     int* counts);

}  // namespace omni
