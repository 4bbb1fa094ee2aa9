#include "omni/detect/nms.hpp"

#include <gtest/gtest.h>

#include "omni/core/error.hpp"

namespace omni {
namespace {

ScoredBox box(double x, double y, double side, double score) {
  return {x, y, x + side, y + side, score, 0};
}

TEST(Nms, OverlapMeasures) {
  const ScoredBox a = box(0, 0, 10, 1), b = box(5, 0, 10, 1), inner = box(2, 2, 4, 1);
  EXPECT_DOUBLE_EQ(box_overlap(a, b, "iou"), 50.0 / 150.0);
  EXPECT_DOUBLE_EQ(box_overlap(a, b, "min"), 0.5);
  EXPECT_DOUBLE_EQ(box_overlap(a, inner, "min"), 1.0);
  EXPECT_DOUBLE_EQ(box_overlap(a, inner, "iou"), 16.0 / 100.0);
  EXPECT_EQ(box_overlap(a, box(20, 20, 5, 1), "iou"), 0.0);
}

TEST(Nms, GreedyKeepsLocalMaximaInScoreOrder) {
  // Two clusters of shifted windows and a lone one.
  std::vector<ScoredBox> boxes = {box(0, 0, 80, 0.5),     box(4, 0, 80, 0.9),
                                  box(8, 4, 80, 0.7),     box(200, 200, 80, 0.3),
                                  box(204, 196, 80, 0.8), box(400, 0, 80, 0.1)};
  NmsOptions o;
  non_maximum_suppression(boxes, o);
  ASSERT_EQ(boxes.size(), 3u);
  EXPECT_EQ(boxes[0].score, 0.9);
  EXPECT_EQ(boxes[1].score, 0.8);
  EXPECT_EQ(boxes[2].score, 0.1);
}

TEST(Nms, ThresholdAndMeasureDecide) {
  // Overlap of two 80-px boxes 40 px apart: 0.5 of either, IoU 1/3.
  const std::vector<ScoredBox> pair = {box(0, 0, 80, 1), box(40, 0, 80, 0.5)};
  auto run = [&](const std::string& m, double t) {
    std::vector<ScoredBox> b = pair;
    non_maximum_suppression(b, {m, t});
    return b.size();
  };
  EXPECT_EQ(run("min", 0.45), 1u);
  EXPECT_EQ(run("min", 0.55), 2u);
  EXPECT_EQ(run("iou", 0.45), 2u);
  EXPECT_EQ(run("iou", 0.3), 1u);
  EXPECT_EQ(run("none", 0.3), 2u);
  // A suppressed box suppresses nothing: a chain a > b > c with a, c apart keeps a and c.
  std::vector<ScoredBox> chain = {box(0, 0, 80, 1), box(30, 0, 80, 0.9), box(60, 0, 80, 0.8)};
  non_maximum_suppression(chain, {"min", 0.5});
  ASSERT_EQ(chain.size(), 2u);
  EXPECT_EQ(chain[1].score, 0.8);
}

TEST(Nms, OptionsAreChecked) {
  NmsOptions o;
  o.overlap = "max";
  EXPECT_THROW(check_options(o), Error);
  o.overlap = "iou";
  o.threshold = 0;
  EXPECT_THROW(check_options(o), Error);
}

}  // namespace
}  // namespace omni
