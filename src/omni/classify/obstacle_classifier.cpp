#include "omni/classify/obstacle_classifier.hpp"

#include <atomic>
#include <filesystem>

#include "omni/classify/geometry_features.hpp"
#include "omni/classify/image_buffer.hpp"
#include "omni/core/error.hpp"
#include "omni/core/options.hpp"
#include "omni/core/shipped_files.hpp"

namespace omni {

namespace {

std::atomic<std::uint64_t> g_serial{0};

// Per-thread buffers of one model: no allocation per obstacle once grown.
struct Scratch {
  std::uint64_t serial = 0;
  BowFeatureExtractor extractor;
  cv::Mat image, shrunk;  // buffers: the cut works on views of them (image_view)
  std::vector<float> features;
};

Scratch& scratch_for(const ClassifierModel& model, std::uint64_t serial) {
  thread_local Scratch s;
  if (s.serial != serial) {
    s.extractor = BowFeatureExtractor(model.descriptor, &model.codebook);
    s.features.assign(std::size_t(model.num_features()), 0.0F);
    s.serial = serial;
  }
  return s;
}

}  // namespace

void ClassifierOptions::check() const {
  require(pedestrian_threshold >= 0 && pedestrian_threshold <= 1, "pedestrian_threshold",
          "a probability in [0, 1]");
  require(agv_threshold >= 0 && agv_threshold <= 1, "agv_threshold", "a probability in [0, 1]");
}

ObjectClass decide_class(double p_pedestrian, double p_agv, double height_m,
                         const ClassifierOptions& options) {
  const bool ped = p_pedestrian >= options.pedestrian_threshold && p_pedestrian > 0;
  const bool agv = p_agv >= options.agv_threshold && p_agv > 0;
  if (ped && agv) return p_pedestrian >= p_agv ? ObjectClass::kPedestrian : ObjectClass::kAgv;
  if (ped) return ObjectClass::kPedestrian;
  if (agv) return ObjectClass::kAgv;
  return height_m > kLargeObstacleHeightM ? ObjectClass::kLargeObstacle
                                          : ObjectClass::kSmallObstacle;
}

std::string resolve_classifier_model(const std::string& option) {
  if (option.empty() || option == "none") return "";
  if (option != "auto") return option;
  namespace fs = std::filesystem;
  const fs::path local = fs::path("models") / "obstacle-classifier.json";
  std::error_code ec;
  if (fs::is_regular_file(local, ec)) return local.string();
  const fs::path shipped = find_shipped(local);
  return fs::is_regular_file(shipped, ec) ? shipped.string() : "";
}

ObstacleClassifier::ObstacleClassifier(const Rig& rig, const ClassifierOptions& options)
    : camera_(rig.left()), options_(options) {
  check_options(options_);
  model_path_ = resolve_classifier_model(options_.model);
  if (model_path_.empty()) return;
  model_ = std::make_shared<const ClassifierModel>(ClassifierModel::load(model_path_));
  serial_ = ++g_serial;
}

ObstacleClassifier::ObstacleClassifier(const Rig& rig, const ClassifierOptions& options,
                                       std::shared_ptr<const ClassifierModel> model)
    : camera_(rig.left()), options_(options), model_(std::move(model)) {
  check_options(options_);
  if (model_) serial_ = ++g_serial;
}

bool ObstacleClassifier::features(const cv::Mat& left, const Cuboid& cuboid, cv::Mat& image,
                                  std::vector<float>& features) const {
  OMNI_CHECK(model_) << "a classifier with a model";
  const ObstacleImageGeometry g = obstacle_image_geometry(camera_, cuboid, model_->image);
  Scratch& s = scratch_for(*model_, serial_);
  if (!cut_obstacle_image(left, g, image, &s.shrunk)) return false;
  features.resize(std::size_t(model_->num_features()));
  model_->features(s.extractor, image, obstacle_shape(cuboid), features.data());
  return true;
}

Classification ObstacleClassifier::classify_features(const float* features, double height_m) const {
  Classification c;
  if (model_) {
    c.p_pedestrian = BoostModel::probability(model_->pedestrian.score(features));
    c.p_agv = BoostModel::probability(model_->agv.score(features));
  }
  c.cls = decide_class(c.p_pedestrian, c.p_agv, height_m, options_);
  return c;
}

void ObstacleClassifier::classify(const cv::Mat& left, const std::vector<Obstacle>& obstacles,
                                  std::vector<Classification>& out, ThreadPool* pool) const {
  out.resize(obstacles.size());
  if (model_) {
    if (left.type() != CV_8UC1 || left.cols != camera_.model.width() ||
        left.rows != camera_.model.height())
      throw Error("", "left image",
                  "an 8-bit gray image of the rig's size " + std::to_string(camera_.model.width()) +
                      " x " + std::to_string(camera_.model.height()),
                  std::to_string(left.cols) + " x " + std::to_string(left.rows) + ", type " +
                      std::to_string(left.type()));
  }
  const auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Cuboid& cuboid = obstacles[i].cuboid;
      Classification& c = out[i];
      c = Classification{};
      if (model_) {
        Scratch& s = scratch_for(*model_, serial_);
        const ObstacleImageGeometry g = obstacle_image_geometry(camera_, cuboid, model_->image);
        cv::Mat view = g.valid ? image_view(s.image, g.size, CV_8UC1) : cv::Mat();
        if (cut_obstacle_image(left, g, view, &s.shrunk)) {
          model_->features(s.extractor, view, obstacle_shape(cuboid), s.features.data());
          c = classify_features(s.features.data(), cuboid.size.z());
          continue;
        }
      }
      c.cls = decide_class(0.0, 0.0, cuboid.size.z(), options_);
    }
  };
  if (pool && pool->size() > 1 && obstacles.size() > 1)
    pool->parallel_for(0, obstacles.size(), run, obstacles.size());
  else
    run(0, obstacles.size());
}

}  // namespace omni
