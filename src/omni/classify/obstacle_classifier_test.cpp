#include "omni/classify/obstacle_classifier.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "omni/core/random.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

// A boosted model of one tree that gives every sample the score `s` (no split, equal leaves),
// or, with feature >= 0, s when x[feature] >= thr and -s otherwise.
BoostModel constant_model(const nlohmann::json& layout, int num_features, float s, int feature = -1,
                          float thr = 0) {
  BoostModel m(BoostVariant::kReal, 2, num_features, layout);
  const float inf = std::numeric_limits<float>::infinity();
  if (feature < 0) {
    const std::int32_t f[3] = {0, 0, 0};
    const float t[3] = {inf, inf, inf}, l[4] = {s, s, s, s};
    m.add_tree(f, t, l);
  } else {
    const std::int32_t f[3] = {feature, 0, 0};
    const float t[3] = {thr, inf, inf}, l[4] = {-s, -s, s, s};
    m.add_tree(f, t, l);
  }
  return m;
}

std::shared_ptr<ClassifierModel> tiny_model(float ped, float agv, int words = 4,
                                            std::vector<std::string> geometry = {}) {
  auto m = std::make_shared<ClassifierModel>();
  m->geometry = std::move(geometry);
  SplitMix64 rng{11};
  std::vector<float> centers(std::size_t(words) * Codebook::kDims);
  for (float& v : centers) v = float(rng.uniform() * 0.3);
  m->codebook = Codebook(centers);
  m->pedestrian = constant_model(m->layout(), m->num_features(), ped);
  m->agv = constant_model(m->layout(), m->num_features(), agv);
  return m;
}

cv::Mat textured(int size) {
  cv::Mat img(size, size, CV_8UC1);
  SplitMix64 rng{2};
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) img.at<std::uint8_t>(y, x) = std::uint8_t(rng.below(256));
  return img;
}

Obstacle obstacle(double x, double y, double height) {
  Obstacle o;
  o.cuboid.center = Eigen::Vector3d(x, y, height / 2);
  o.cuboid.size = Eigen::Vector3d(0.6, 0.6, height);
  return o;
}

TEST(ObstacleClassifier, DecisionRule) {
  const ClassifierOptions o;
  EXPECT_EQ(decide_class(0.9, 0.1, 1.8, o), ObjectClass::kPedestrian);
  EXPECT_EQ(decide_class(0.1, 0.9, 1.8, o), ObjectClass::kAgv);
  EXPECT_EQ(decide_class(0.7, 0.9, 1.8, o), ObjectClass::kAgv);  // both: the more probable
  EXPECT_EQ(decide_class(0.95, 0.9, 1.8, o), ObjectClass::kPedestrian);
  EXPECT_EQ(decide_class(0.2, 0.3, 0.51, o), ObjectClass::kLargeObstacle);
  EXPECT_EQ(decide_class(0.2, 0.3, 0.5, o), ObjectClass::kSmallObstacle);
  ClassifierOptions strict;
  strict.pedestrian_threshold = 0.95;
  EXPECT_EQ(decide_class(0.9, 0.1, 1.8, strict), ObjectClass::kLargeObstacle);
}

TEST(ObstacleClassifier, ClassifiesWithTheModelsProbabilities) {
  DefaultRigOptions ro;
  ro.image_size = 256;
  const Rig rig = default_forklift_rig(ro);
  const std::vector<Obstacle> obs{obstacle(3, 1, 1.8), obstacle(-2, 2, 0.3), obstacle(0, 0, 60)};
  const cv::Mat left = textured(256);
  std::vector<Classification> out;
  ThreadPool pool(2);

  ObstacleClassifier(rig, {}, tiny_model(1.0F, -1.0F)).classify(left, obs, out, &pool);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].cls, ObjectClass::kPedestrian);
  EXPECT_NEAR(out[0].p_pedestrian, 1.0 / (1.0 + std::exp(-2.0)), 1e-6);
  EXPECT_NEAR(out[0].p_agv, 1.0 / (1.0 + std::exp(2.0)), 1e-6);
  EXPECT_EQ(out[1].cls, ObjectClass::kPedestrian);
  // 60 m tall: its top is above the cameras, outside the lens: probabilities 0, by height.
  EXPECT_EQ(out[2].cls, ObjectClass::kLargeObstacle);
  EXPECT_EQ(out[2].p_pedestrian, 0.0);

  ObstacleClassifier(rig, {}, tiny_model(1.0F, 2.0F)).classify(left, obs, out, nullptr);
  EXPECT_EQ(out[0].cls, ObjectClass::kAgv);  // both take it, AGV more probable

  ObstacleClassifier(rig, {}, tiny_model(-1.0F, -1.0F)).classify(left, obs, out, &pool);
  EXPECT_EQ(out[0].cls, ObjectClass::kLargeObstacle);
  EXPECT_EQ(out[1].cls, ObjectClass::kSmallObstacle);

  ClassifierOptions off;
  off.model = "none";
  const ObstacleClassifier none(rig, off);
  EXPECT_TRUE(none.empty());
  none.classify(left, obs, out);
  EXPECT_EQ(out[0].cls, ObjectClass::kLargeObstacle);
  EXPECT_EQ(out[1].cls, ObjectClass::kSmallObstacle);

  EXPECT_THROW(ObstacleClassifier(rig, {}, tiny_model(1, 1)).classify(textured(100), obs, out),
               Error);
}

TEST(ObstacleClassifier, FeaturesSeeTheObstacleImage) {
  // A model that splits on one feature tells two textures apart: the features come from the
  // obstacle's image, not from elsewhere in the frame.
  DefaultRigOptions ro;
  ro.image_size = 256;
  const Rig rig = default_forklift_rig(ro);
  auto m = tiny_model(0, 0);
  const ObstacleClassifier probe(rig, {}, m);
  cv::Mat flat(256, 256, CV_8UC1, cv::Scalar(100)), img;
  std::vector<float> f_flat, f_tex;
  ASSERT_TRUE(probe.features(flat, obstacle(3, 1, 1.8).cuboid, img, f_flat));
  ASSERT_TRUE(probe.features(textured(256), obstacle(3, 1, 1.8).cuboid, img, f_tex));
  EXPECT_EQ(std::max(img.cols, img.rows), 100);
  // Flat: every descriptor is 0, all in the word nearest the origin.
  std::vector<std::uint16_t> w0(1);
  const std::vector<float> zero(Codebook::kDims, 0.0F);
  m->codebook.assign(zero.data(), 1, w0.data());
  EXPECT_FLOAT_EQ(f_flat[w0[0]], 1.0F);
  EXPECT_NE(f_tex, f_flat);
}

TEST(ObstacleClassifier, GeometryFeaturesFollowTheWordHistograms) {
  DefaultRigOptions ro;
  ro.image_size = 256;
  const Rig rig = default_forklift_rig(ro);
  auto m = tiny_model(0, -2, 4, {"height_m", "distance_m"});  // never an AGV (p 0.02)
  ASSERT_EQ(m->num_features(), 25 * 4 + 2);
  EXPECT_EQ(m->layout()["geometry"], nlohmann::json({"height_m", "distance_m"}));
  EXPECT_EQ(tiny_model(0, 0)->layout().count("geometry"), 0u);  // the paper's layout unchanged
  const ObstacleClassifier probe(rig, {}, m);
  cv::Mat img;
  std::vector<float> f;
  ASSERT_TRUE(probe.features(textured(256), obstacle(3, 4, 1.8).cuboid, img, f));
  ASSERT_EQ(f.size(), 102u);
  EXPECT_FLOAT_EQ(f[100], 1.8F);  // the cuboid's height
  EXPECT_FLOAT_EQ(f[101], 5.0F);  // its ground distance, |(3, 4)|
  // A pedestrian model that splits on the height: a 1.8 m obstacle is a person, a 1.1 m one
  // (a pallet load of the same look) is not.
  m->pedestrian = constant_model(m->layout(), m->num_features(), 2.0F, 100, 1.4F);
  std::vector<Classification> out;
  ObstacleClassifier(rig, {}, m)
      .classify(textured(256), {obstacle(3, 1, 1.8), obstacle(3, 1, 1.1)}, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].cls, ObjectClass::kPedestrian);
  EXPECT_EQ(out[1].cls, ObjectClass::kLargeObstacle);
  // The footprint's sides, longer first whatever the cuboid's axes.
  auto sides = tiny_model(0, -2, 4, {"width_m", "length_m"});
  Obstacle wide = obstacle(3, 4, 1.3);
  wide.cuboid.size = Eigen::Vector3d(0.9, 2.2, 1.3);
  ASSERT_TRUE(ObstacleClassifier(rig, {}, sides).features(textured(256), wide.cuboid, img, f));
  ASSERT_EQ(f.size(), 102u);
  EXPECT_FLOAT_EQ(f[100], 0.9F);
  EXPECT_FLOAT_EQ(f[101], 2.2F);
}

// NaN, empty, enormous and badly rotated cuboids: no crash, probabilities in [0, 1].
TEST(ObstacleClassifier, DegenerateCuboidsDoNotBreakIt) {
  DefaultRigOptions ro;
  ro.image_size = 256;
  const Rig rig = default_forklift_rig(ro);
  std::vector<Obstacle> obs(4);
  obs[0].cuboid.center = Eigen::Vector3d(std::nan(""), 1, 1);  // NaN
  obs[0].cuboid.size = Eigen::Vector3d(1, 1, 1);
  obs[1].cuboid.center = Eigen::Vector3d(3, 0, 0);    // zero size
  obs[2].cuboid.center = Eigen::Vector3d(0, 0, 0.1);  // huge, around the rig
  obs[2].cuboid.size = Eigen::Vector3d(1e6, 1e6, 0.2);
  obs[3] = obstacle(2, -2, 1.0);
  obs[3].cuboid.yaw = std::numeric_limits<double>::infinity();
  std::vector<Classification> out;
  ObstacleClassifier(rig, {}, tiny_model(1.0F, -1.0F)).classify(textured(256), obs, out);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0].p_pedestrian, 0.0);
  for (const Classification& c : out) {
    EXPECT_GE(c.p_pedestrian, 0.0);
    EXPECT_LE(c.p_pedestrian, 1.0);
  }
  EXPECT_EQ(out[0].cls, ObjectClass::kLargeObstacle);  // NaN: no image, classed by height (1 m)
}

TEST(ClassifierModel, FileRoundTripAndMismatches) {
  const auto dir = testing::fresh_temp_dir("classifier_model");
  const std::string path = (dir / "m.json").string();
  auto m = tiny_model(0.5F, -0.25F);
  m->info = {{"command", "test"}};
  m->save(path);
  const ClassifierModel r = ClassifierModel::load(path);
  EXPECT_EQ(r.to_json(), m->to_json());

  const auto expect_error = [&](nlohmann::json doc, const std::string& field) {
    std::ofstream(path, std::ios::trunc) << doc.dump();
    try {
      ClassifierModel::load(path);
      FAIL() << field;
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), path) << e.what();
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  nlohmann::json doc = m->to_json();
  doc["format_version"] = 2;
  expect_error(doc, "format_version");
  doc = m->to_json();
  doc["layout"]["words"] = 5;
  expect_error(doc, "codebook");
  doc = m->to_json();
  doc["layout"]["orientations"] = 8;
  expect_error(doc, "layout");
  doc = m->to_json();
  doc["agv"]["layout"]["stride_px"] = 1;
  expect_error(doc, "agv.layout");
  doc = m->to_json();
  doc.erase("pedestrian");
  expect_error(doc, "pedestrian");
  // Geometry features: a round trip, and names this build does not compute.
  auto g = tiny_model(0.5F, -0.25F, 4, {"distance_m"});
  g->save(path);
  EXPECT_EQ(ClassifierModel::load(path).geometry, std::vector<std::string>{"distance_m"});
  doc = g->to_json();
  doc["layout"]["geometry"] = {"volume_m3"};
  expect_error(doc, "layout.geometry");
  doc["layout"]["geometry"] = {"distance_m", "distance_m"};
  expect_error(doc, "layout.geometry");
  doc = g->to_json();
  doc["layout"].erase("geometry");  // the boosted models still expect 101 features
  expect_error(doc, "layout");
  std::ofstream(path, std::ios::trunc) << "{not json";
  EXPECT_THROW(ClassifierModel::load(path), Error);

  ClassifierOptions o;
  o.model = (dir / "missing.json").string();
  EXPECT_THROW(ObstacleClassifier(default_forklift_rig(), o), Error);
  EXPECT_EQ(resolve_classifier_model("none"), "");
  EXPECT_EQ(resolve_classifier_model(""), "");
  EXPECT_EQ(resolve_classifier_model("x.json"), "x.json");
}

}  // namespace
}  // namespace omni
