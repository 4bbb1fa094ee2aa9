#pragma once
// The obstacle classifier's model file (docs/formats.md, "Obstacle classifier model"): one
// versioned JSON document holding the feature layout, the codebook and the two boosted models
// (pedestrian vs rest, AGV vs rest), with the trainer's provenance.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "omni/boost/model.hpp"
#include "omni/classify/bow_features.hpp"
#include "omni/classify/geometry_features.hpp"

namespace omni {

struct ClassifierModel {
  static constexpr int kFormatVersion = 1;
  static constexpr const char* kFormat = "omnistereo-obstacle-classifier";

  ObstacleImageOptions image;
  DescriptorOptions descriptor;
  Codebook codebook;
  // Geometry features after the word histograms (geometry_features.hpp); empty: the paper's
  // appearance-only features.
  std::vector<std::string> geometry;
  BoostModel pedestrian, agv;  // scores: half log-odds of the class against the rest
  nlohmann::json info = nlohmann::json::object();  // provenance (free-form)

  nlohmann::json layout() const {
    return bow_feature_layout(image, descriptor, codebook.words(), geometry);
  }
  int num_features() const { return kWordRegions * codebook.words() + int(geometry.size()); }
  int num_histogram_features() const { return kWordRegions * codebook.words(); }
  // The model's features of an obstacle image, num_features() floats at out: the word histograms
  // (extractor built on this model's descriptor options and codebook), then the geometry
  // features of the obstacle's shape. The classifier and the trainer both use it.
  void features(BowFeatureExtractor& extractor, const cv::Mat& image, const ObstacleShape& shape,
                float* out) const;

  // Writes the file; throws omni::Error naming it when it cannot be written.
  void save(const std::string& path) const;
  nlohmann::json to_json() const;
  // Reads and checks a model file: malformed JSON, a wrong format or version, a layout this code
  // cannot compute, a codebook whose size is not the layout's words, or a boosted model whose
  // layout or feature count differs from the file's layout: omni::Error naming the file, the
  // field and what differs.
  static ClassifierModel load(const std::string& path);
  static ClassifierModel from_json(const nlohmann::json& doc, const std::string& file);
};

}  // namespace omni
