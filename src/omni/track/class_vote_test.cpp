#include "omni/track/class_vote.hpp"

#include <gtest/gtest.h>

#include "omni/track/tracker.hpp"

namespace omni {
namespace {

constexpr ObjectClass P = ObjectClass::kPedestrian;
constexpr ObjectClass A = ObjectClass::kAgv;
constexpr ObjectClass L = ObjectClass::kLargeObstacle;
constexpr ObjectClass S = ObjectClass::kSmallObstacle;

TEST(ClassVote, MajorityOfTheLastWindowOnly) {
  // The older agv entries fall outside the last 5.
  const std::vector<ObjectClass> h = {A, A, A, A, P, L, P, P, A};
  EXPECT_EQ(majority_class(h, 5), P);  // last 5: P L P P A -> P 3
  EXPECT_EQ(majority_class(h, 9), A);  // all 9: A 5
  EXPECT_EQ(majority_class(h, 1), A);  // the last one
  // Fewer entries than the window: all of them.
  EXPECT_EQ(majority_class(std::vector<ObjectClass>{L, S, S}, 5), S);
}

TEST(ClassVote, TieGoesToTheMostRecentOfTheTied) {
  EXPECT_EQ(majority_class(std::vector<ObjectClass>{P, P, A, A, L}, 5), A);  // P 2, A 2: A later
  EXPECT_EQ(majority_class(std::vector<ObjectClass>{A, P, A, P, S}, 5), P);
  EXPECT_EQ(majority_class(std::vector<ObjectClass>{P, A}, 5), A);
  // A lone latest class does not win against a pair.
  EXPECT_EQ(majority_class(std::vector<ObjectClass>{P, P, L, S, A}, 5), P);
}

TEST(ClassVote, YoungTracksKeepTheirSingleFrameClass) {
  ClassVoteOptions o;  // min_age 5, window 5
  const std::vector<ObjectClass> h = {P, P, P, P, A};
  EXPECT_EQ(voted_class(h, 5, o), A);  // 5 frames old: not older than 5
  EXPECT_EQ(voted_class(h, 6, o), P);
  o.enabled = false;
  EXPECT_EQ(voted_class(h, 60, o), A);
}

TEST(ClassVote, OptionsRanges) {
  ClassVoteOptions o;
  EXPECT_NO_THROW(o.check());
  o.window = 0;
  EXPECT_THROW(o.check(), Error);
}

Obstacle person(double x, ObjectClass cls) {
  Obstacle o;
  o.cls = cls;
  o.cuboid.center = {x, 1, 0.9};
  o.cuboid.size = {0.5, 0.5, 1.8};
  return o;
}

TEST(ClassVote, AppliedToTrackedObstaclesFiltersAFalseFrame) {
  TrackerOptions to;
  Tracker t(to);
  const Rigid3 p = Rigid3::identity();
  // One standing person classified pedestrian for 6 frames, then once as AGV, then coasting.
  const std::vector<ObjectClass> seq = {P, P, P, P, P, P, A};
  std::vector<Obstacle> list;
  for (std::size_t k = 0; k < seq.size(); ++k) {
    list = {person(3, seq[k])};
    t.update(std::int64_t(k) * 100'000'000, &p, list);
    apply_class_vote(t, to.vote, list);
    ASSERT_EQ(list.size(), 1u);
    ASSERT_TRUE(list[0].frame_class);
    EXPECT_EQ(*list[0].frame_class, seq[k]);
    EXPECT_EQ(list[0].cls, P) << "frame " << k;
    EXPECT_EQ(list[0].class_history.size(), std::min<std::size_t>(k + 1, 5));
  }
  EXPECT_EQ(list[0].class_history, (std::vector<ObjectClass>{P, P, P, P, A}));
  // A young track's false frame is not filtered: its class is the frame's.
  Tracker young(to);
  list = {person(3, A)};
  young.update(0, &p, list);
  apply_class_vote(young, to.vote, list);
  EXPECT_EQ(list[0].cls, A);
  // The coasting output votes too (its frame class: the last detection's).
  list.clear();
  t.update(7 * 100'000'000, &p, list);
  apply_class_vote(t, to.vote, list);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].track_state, "coasting");
  EXPECT_EQ(*list[0].frame_class, A);
  EXPECT_EQ(list[0].cls, P);
  // Hypotheses (no track state) are left alone.
  std::vector<Obstacle> hyps = {person(5, S)};
  apply_class_vote(t, to.vote, hyps);
  EXPECT_FALSE(hyps[0].frame_class);
  EXPECT_EQ(hyps[0].cls, S);
}

}  // namespace
}  // namespace omni
