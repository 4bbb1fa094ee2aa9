#pragma once
// The classification features of an obstacle image (the paper, section V.A): dense descriptors
// (dense_descriptor.hpp) -> nearest codebook word (codebook.hpp) -> word histograms over the 25
// regions (word_histograms.hpp): 25 K floats, feature = region * K + word.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "omni/classify/codebook.hpp"
#include "omni/classify/dense_descriptor.hpp"
#include "omni/classify/obstacle_image.hpp"
#include "omni/classify/word_histograms.hpp"

namespace omni {

// The feature layout a classifier model is trained for (stored in the model file and checked at
// load): kind "bow-hog", the obstacle image's size and margin, the descriptor options, the
// number of words, the regions and the feature order; with geometry features
// (geometry_features.hpp), their names, after the 25 K histogram features.
nlohmann::json bow_feature_layout(const ObstacleImageOptions& image,
                                  const DescriptorOptions& descriptor, int words,
                                  const std::vector<std::string>& geometry = {});

// Computes the features of obstacle images; holds its scratch (one extractor per thread).
class BowFeatureExtractor {
 public:
  BowFeatureExtractor() = default;
  // codebook must outlive the extractor.
  BowFeatureExtractor(const DescriptorOptions& descriptor, const Codebook* codebook);
  int num_features() const { return kWordRegions * (codebook_ ? codebook_->words() : 0); }
  // image: 8-bit gray obstacle image; out: num_features() floats.
  void compute(const cv::Mat& image, float* out);
  // The descriptors of the last compute() (the trainer samples them for the codebook).
  const DescriptorGrid& descriptors() const { return grid_; }

 private:
  DenseDescriptor descriptor_;
  const Codebook* codebook_ = nullptr;
  DescriptorGrid grid_;
  std::vector<std::uint16_t> words_;
  std::vector<int> counts_;
};

}  // namespace omni
