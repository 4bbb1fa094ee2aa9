// GCC 12 warns about copying a disengaged std::optional<RotatedBox> (GtObject::image_box_left)
// out of brace-initialised lists: a known false positive (GCC bug 80635).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "omni/eval/classification.hpp"

#include <gtest/gtest.h>

#include <cmath>


namespace omni {
namespace {

constexpr ObjectClass P = ObjectClass::kPedestrian;
constexpr ObjectClass A = ObjectClass::kAgv;
constexpr ObjectClass L = ObjectClass::kLargeObstacle;

GtObject gt_object(std::int64_t id, ObjectClass cls, double x, double y) {
  GtObject g;
  g.id = id;
  g.cls = cls;
  g.cuboid.center = {x, y, 0.5};
  g.cuboid.size = {1.2, 0.8, 1.0};
  g.visible_left = g.visible_right = 1.0;
  return g;
}

// A prediction at (x, y) whose final class is voted and whose single-frame class is frame.
Obstacle pred(double x, double y, ObjectClass voted, std::optional<ObjectClass> frame) {
  Obstacle o;
  o.cls = voted;
  o.frame_class = frame;
  o.cuboid.center = {x, y, 0.5};
  o.cuboid.size = {0.4, 0.4, 1.0};
  return o;
}

TEST(Classification, TableIAndConfusionWorkedOutByHand) {
  std::vector<GtFrame> gt(2);
  gt[0].frame = 0;
  gt[0].objects = {gt_object(1, P, 2, 0), gt_object(2, P, 4, 1), gt_object(3, A, 6, -1),
                   gt_object(4, L, -3, 2)};
  gt[1].frame = 1;
  gt[1].objects = {gt_object(1, P, 2, 0.2)};
  std::vector<ResultFrame> res(2);
  res[0].frame = 0;
  res[0].obstacles = {pred(2, 0, P, P), pred(4, 1, P, A), pred(6, -1, A, A), pred(-3, 2, P, L),
                      pred(8, 3, P, P)};  // the last one matches nothing: not in Table I
  res[1].frame = 1;
  res[1].obstacles = {pred(2, 0.2, A, std::nullopt)};  // no vote: its class is single-frame too
  const ClassificationReport r = evaluate_classification(gt, res, EvalOptions{});
  EXPECT_EQ(r.frames, 2);
  EXPECT_EQ(r.matched, 5);
  // Single frame: GT ped -> ped, agv, agv; GT agv -> agv; GT other -> other.
  using Row = std::array<std::int64_t, 3>;
  EXPECT_EQ(r.single_frame.counts[0], (Row{1, 2, 0}));
  EXPECT_EQ(r.single_frame.counts[1], (Row{0, 1, 0}));
  EXPECT_EQ(r.single_frame.counts[2], (Row{0, 0, 1}));
  EXPECT_DOUBLE_EQ(r.single_frame.recall(0), 1.0 / 3);
  EXPECT_DOUBLE_EQ(r.single_frame.precision(0), 1.0);
  EXPECT_DOUBLE_EQ(r.single_frame.recall(1), 1.0);
  EXPECT_DOUBLE_EQ(r.single_frame.precision(1), 1.0 / 3);
  EXPECT_DOUBLE_EQ(r.single_frame.accuracy(), 3.0 / 5);
  // After the vote: GT ped -> ped, ped, agv; GT agv -> agv; GT other -> ped.
  EXPECT_EQ(r.voted.counts[0], (Row{2, 1, 0}));
  EXPECT_EQ(r.voted.counts[2], (Row{1, 0, 0}));
  EXPECT_DOUBLE_EQ(r.voted.recall(0), 2.0 / 3);
  EXPECT_DOUBLE_EQ(r.voted.precision(0), 2.0 / 3);
  EXPECT_DOUBLE_EQ(r.voted.precision(1), 1.0 / 2);
  EXPECT_DOUBLE_EQ(r.voted.recall(2), 0.0);
  EXPECT_TRUE(std::isnan(r.voted.precision(2)));  // nothing predicted other
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["voted"]["confusion"]["other"]["pedestrian"], 1);
  EXPECT_TRUE(j["voted"]["classes"]["other"]["precision"].is_null());
  EXPECT_EQ(j["single_frame"]["classes"]["agv"]["predicted"], 3);
  const std::string text = format_classification(r);
  EXPECT_NE(text.find("Table I"), std::string::npos);
  EXPECT_NE(text.find("33.3 %"), std::string::npos);
}

TEST(Classification, StructureIsNoClassAndEmptyIsNotPerfect) {
  EXPECT_FALSE(eval_class(ObjectClass::kStructure));
  EXPECT_EQ(eval_class(ObjectClass::kSmallObstacle), EvalClass::kOther);
  const ClassConfusion empty;
  EXPECT_TRUE(std::isnan(empty.recall(0)) && std::isnan(empty.precision(0)));
}

}  // namespace
}  // namespace omni
