#pragma once
// The class vote (the paper, section V.B): a track older than min_age frames takes the majority
// of its last `window` single-frame classifications, which filters out a frame's false
// classification; a younger track keeps this frame's class. A tie goes to the most recent of the
// tied classes (the latest evidence, and the rule needs no probabilities, so it holds when the
// classes came from the detectors without a classifier).
#include <span>
#include <vector>

#include "omni/core/cuboid.hpp"
#include "omni/core/options.hpp"
#include "omni/detect/obstacle.hpp"

namespace omni {

class Tracker;

struct ClassVoteOptions {
  bool enabled = true;  // off: the final class is the single-frame class
  int min_age = 5;      // [0, 1000] frames: a track older than this votes (the paper: 5)
  int window = 5;       // [1, 1000]: the last classifications voted over (the paper: 5)
  int history_out = 5;  // [0, 1000]: single-frame classes written with each obstacle
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "vote over the track's classes; off: single-frame class");
    v("min_age", min_age, "[0, 1000] frames, a track older than this takes the vote");
    v("window", window, "[1, 1000], last single-frame classes voted over");
    v("history_out", history_out, "[0, 1000], last single-frame classes written per obstacle");
  }
  void check() const;
};

// The majority of the last `window` entries of history (oldest first); ties to the most recent of
// the tied classes. history must not be empty.
ObjectClass majority_class(std::span<const ObjectClass> history, int window);

// The class a track of this age (frames, this one included) and history reports: the majority
// when age > min_age, else the history's last entry (this frame's class).
ObjectClass voted_class(std::span<const ObjectClass> history, int track_age,
                        const ClassVoteOptions& options);

// After Tracker::update on obstacles: for each tracked obstacle, frame_class = its single-frame
// class (the one the tracker put in the track's history), class_history = the track's last
// history_out classes, cls = the vote. Obstacles whose id names no live track (never the case
// after update) keep their class. Allocates only the histories it writes.
void apply_class_vote(const Tracker& tracker, const ClassVoteOptions& options,
                      std::vector<Obstacle>& obstacles);

}  // namespace omni
