#pragma once
// The obstacle classifier (the paper, section V.B): each obstacle's image cut from the left
// fisheye image (obstacle_image.hpp), its 2500 codebook features (bow_features.hpp) and two
// boosted classifiers, pedestrian vs rest and AGV vs rest, each with a probability estimate.
// An obstacle taken by neither is a large obstacle when taller than kLargeObstacleHeightM (0.5 m),
// else a small one; taken by both, the class with the higher probability wins.
//
// Probabilities: p = 1 / (1 + exp(-2 s)) of the boosted score s (real AdaBoost's score estimates
// half the log-odds; BoostModel::probability); a class takes an obstacle when p >= its threshold.
// docs/classification.md has how well these estimates are calibrated on held-out scenes.
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/classify/classifier_model.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/detect/obstacle.hpp"

namespace omni {

struct ClassifierOptions {
  // Model file. "auto": the shipped models/obstacle-classifier.json when it exists (else the
  // classifier is off); "" or "none": off. Read by the constructor (resolve_classifier_model).
  std::string model = "auto";
  double pedestrian_threshold = 0.5;  // probability, [0, 1]: the pedestrian classifier takes it
  double agv_threshold = 0.5;         // probability, [0, 1]: the AGV classifier takes it

  template <class V>
  void visit(V& v) {
    v("model", model, "model file, auto (the shipped one if present) or none");
    v("pedestrian_threshold", pedestrian_threshold, "[0, 1], probability a pedestrian needs");
    v("agv_threshold", agv_threshold, "[0, 1], probability an AGV needs");
  }
  void check() const;
};

struct Classification {
  ObjectClass cls = ObjectClass::kLargeObstacle;
  double p_pedestrian = 0.0;  // [0, 1]
  double p_agv = 0.0;         // [0, 1]
};

// The class from the two probabilities and the obstacle's height (m), by the rule above.
ObjectClass decide_class(double p_pedestrian, double p_agv, double height_m,
                         const ClassifierOptions& options);

class ObstacleClassifier {
 public:
  ObstacleClassifier() = default;  // empty(): off
  // Loads the model options.model names (resolve_classifier_model); "none" / no shipped model
  // gives an empty (off) classifier. Throws omni::Error naming the file on a bad or mismatched
  // model, and on bad options.
  ObstacleClassifier(const Rig& rig, const ClassifierOptions& options);
  // A classifier with a model in memory (the trainer, tests).
  ObstacleClassifier(const Rig& rig, const ClassifierOptions& options,
                     std::shared_ptr<const ClassifierModel> model);

  bool empty() const { return !model_; }
  const std::string& model_path() const { return model_path_; }
  const ClassifierOptions& options() const { return options_; }
  const ClassifierModel& model() const { return *model_; }

  // One single-frame classification per obstacle, in order (out is resized); left: the left
  // fisheye image (8-bit gray, the rig's size). Obstacles spread over the pool (nullptr: the
  // calling thread). An obstacle whose cuboid leaves the lens's field of view gets
  // probabilities 0 (classed by height). An empty classifier gives every obstacle probabilities
  // 0. Throws omni::Error for an image of the wrong size or type.
  void classify(const cv::Mat& left, const std::vector<Obstacle>& obstacles,
                std::vector<Classification>& out, ThreadPool* pool = nullptr) const;

  // The obstacle image and the features of one cuboid (tools, tests); false when the cuboid
  // leaves the field of view. features: model().num_features() floats.
  bool features(const cv::Mat& left, const Cuboid& cuboid, cv::Mat& image,
                std::vector<float>& features) const;
  // Probabilities from features.
  Classification classify_features(const float* features, double height_m) const;

 private:
  RigCamera camera_;
  ClassifierOptions options_;
  std::shared_ptr<const ClassifierModel> model_;
  std::string model_path_;
  std::uint64_t serial_ = 0;  // identifies the model for the per-thread scratch
};

// The model file a classifier.model option names: the path itself; for "auto" the shipped
// models/obstacle-classifier.json (under the working directory, then in the shipped files' roots,
// core/shipped_files.hpp: an install's share/omnistereo, the source tree) or "" when there is none; "" for "" or "none".
std::string resolve_classifier_model(const std::string& option);

}  // namespace omni
