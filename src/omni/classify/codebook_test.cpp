#include "omni/classify/codebook.hpp"

#include <gtest/gtest.h>

#include "omni/classify/word_histograms.hpp"
#include "omni/core/error.hpp"
#include "omni/core/random.hpp"

namespace omni {
namespace {

std::vector<float> random_rows(std::size_t n, std::uint64_t seed) {
  SplitMix64 rng{seed};
  std::vector<float> v(n * Codebook::kDims);
  for (float& x : v) x = float(rng.uniform());
  return v;
}

TEST(Codebook, AssignIsTheBruteForceNearestCentre) {
  for (int words : {100, 13, 2}) {
    const Codebook cb(random_rows(std::size_t(words), 7 + std::uint64_t(words)));
    const std::size_t n = 103;  // not a multiple of the kernel's 4
    const std::vector<float> x = random_rows(n, 99);
    std::vector<std::uint16_t> got(n);
    cb.assign(x.data(), n, got.data());
    std::size_t exact = 0;
    for (std::size_t i = 0; i < n; ++i) {
      int best = 0;
      double best_d = 1e300;
      for (int k = 0; k < words; ++k) {
        double d = 0;
        for (int j = 0; j < Codebook::kDims; ++j) {
          const double e = double(x[i * Codebook::kDims + j]) - cb.center(k)[j];
          d += e * e;
        }
        if (d < best_d) best_d = d, best = k;
      }
      // The fixed-point kernel may take a near tie: the chosen centre is as near as the best
      // within the rounding of 24 values to 1/4096.
      double dg = 0;
      for (int j = 0; j < Codebook::kDims; ++j) {
        const double e = double(x[i * Codebook::kDims + j]) - cb.center(got[i])[j];
        dg += e * e;
      }
      EXPECT_LE(dg, best_d + 1e-3) << words << " " << i << " got " << got[i] << " want " << best;
      exact += got[i] == best;
    }
    EXPECT_GE(exact, n - 2) << words;
  }
}

TEST(Codebook, KMeansFindsSeparatedBlobsDeterministically) {
  SplitMix64 rng{3};
  std::vector<float> x;
  for (int i = 0; i < 3000; ++i) {
    const int blob = i % 3;
    for (int j = 0; j < Codebook::kDims; ++j)
      x.push_back(float((j % 3 == blob ? 1.0 : 0.0) + 0.05 * (rng.uniform() - 0.5)));
  }
  CodebookTrainOptions o;
  o.words = 3;
  const Codebook a = train_codebook(x.data(), 3000, o), b = train_codebook(x.data(), 3000, o);
  EXPECT_EQ(a.centers(), b.centers());
  std::vector<std::uint16_t> w(3);
  a.assign(x.data(), 3, w.data());
  EXPECT_NE(w[0], w[1]);
  EXPECT_NE(w[1], w[2]);
  EXPECT_NE(w[0], w[2]);
  for (int k = 0; k < 3; ++k) {
    double sum = 0;
    for (int j = 0; j < Codebook::kDims; ++j) sum += a.center(k)[j];
    EXPECT_NEAR(sum, 8.0, 0.1);  // 8 of the 24 values are 1
  }
  EXPECT_THROW(train_codebook(x.data(), 2, o), Error);
}

TEST(Codebook, JsonRoundTripAndErrors) {
  const Codebook cb(random_rows(5, 1));
  EXPECT_EQ(Codebook::from_json(cb.to_json(), "f", "codebook").centers(), cb.centers());
  nlohmann::json bad = cb.to_json();
  bad[2].erase(0);
  try {
    Codebook::from_json(bad, "model.json", "codebook");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "model.json");
    EXPECT_EQ(e.field(), "codebook[2]");
  }
}

// The 25 regions counted directly, one region at a time.
std::vector<float> reference_histograms(const std::vector<std::uint16_t>& words, int cols, int rows,
                                        int K) {
  std::vector<float> out;
  for (const auto& [pr, pc] :
       std::vector<std::pair<int, int>>{{1, 1}, {1, 2}, {2, 1}, {2, 2}, {4, 4}})
    for (int r = 0; r < pr; ++r)
      for (int c = 0; c < pc; ++c) {
        std::vector<float> h(std::size_t(K), 0.0F);
        int n = 0;
        for (int j = 0; j < rows; ++j)
          for (int i = 0; i < cols; ++i) {
            // 4x4 cell of the position, then the partition's region from it.
            const int cy = std::min(3, 4 * j / rows), cx = std::min(3, 4 * i / cols);
            if (cy * pr / 4 != r || cx * pc / 4 != c) continue;
            ++h[words[std::size_t(j * cols + i)]];
            ++n;
          }
        for (float& v : h) v = n ? v / float(n) : 0.0F;
        out.insert(out.end(), h.begin(), h.end());
      }
  return out;
}

TEST(WordHistograms, MatchTheDirectCount) {
  SplitMix64 rng{5};
  for (const auto& [cols, rows] :
       std::vector<std::pair<int, int>>{{50, 35}, {7, 3}, {1, 1}, {2, 9}}) {
    const int K = 11;
    std::vector<std::uint16_t> words(std::size_t(cols * rows));
    for (auto& w : words) w = std::uint16_t(rng.below(K));
    std::vector<float> got(25 * K);
    std::vector<int> counts(16 * K);
    word_histograms(words.data(), cols, rows, K, got.data(), counts.data());
    const std::vector<float> want = reference_histograms(words, cols, rows, K);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t f = 0; f < got.size(); ++f) EXPECT_NEAR(got[f], want[f], 1e-6) << f;
    // Every non-empty region's histogram sums to 1.
    for (int r = 0; r < 25; ++r) {
      double s = 0;
      for (int k = 0; k < K; ++k) s += got[std::size_t(r * K + k)];
      EXPECT_TRUE(std::abs(s - 1.0) < 1e-5 || s == 0.0) << r;
    }
  }
}

}  // namespace
}  // namespace omni
