#include "omni/classify/bow_features.hpp"

#include "omni/core/error.hpp"

namespace omni {

nlohmann::json bow_feature_layout(const ObstacleImageOptions& image,
                                  const DescriptorOptions& descriptor, int words,
                                  const std::vector<std::string>& geometry) {
  nlohmann::json layout = {{"kind", "bow-hog"},
          {"image_px", image.size_px},
          {"image_margin", image.margin},
          {"cell_px", descriptor.cell_px},
          {"cells", DescriptorOptions::kCells},
          {"orientations", DescriptorOptions::kOrientations},
          {"descriptor_dims", DescriptorOptions::kDims},
          {"stride_px", descriptor.stride_px},
          {"norm_eps", descriptor.norm_eps},
          {"words", words},
          {"regions", "1x1,1x2,2x1,2x2,4x4"},
          {"feature_order", "region * words + word"},
          {"num_features", kWordRegions * words + int(geometry.size())}};
  // A model without geometry features keeps the layout of the files written before they existed.
  if (!geometry.empty()) {
    layout["geometry"] = geometry;
    layout["feature_order"] = "region * words + word, then geometry";
  }
  return layout;
}

BowFeatureExtractor::BowFeatureExtractor(const DescriptorOptions& descriptor,
                                         const Codebook* codebook)
    : descriptor_(descriptor), codebook_(codebook) {
  OMNI_CHECK(codebook_ && !codebook_->empty()) << "a codebook";
  counts_.resize(16 * std::size_t(codebook_->words()));
}

void BowFeatureExtractor::compute(const cv::Mat& image, float* out) {
  descriptor_.compute(image, grid_);
  words_.resize(grid_.size());
  codebook_->assign(grid_.data.data(), grid_.size(), words_.data());
  word_histograms(words_.data(), grid_.cols, grid_.rows, codebook_->words(), out, counts_.data());
}

}  // namespace omni
