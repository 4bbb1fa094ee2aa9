#pragma once
// Track-to-detection association: a gated cost between each track's predicted position and each
// detection's footprint, then a one-to-one minimum-cost assignment.
//
// The assignment is the Hungarian method (core/assignment.hpp), not greedy on sorted costs: when
// two people pass each other the greedy choice of the single closest pair can force the other
// pair across (an identity swap), while the optimum of the total cost keeps both; with at most a
// few dozen tracks and detections it costs microseconds, and the evaluation's IDF1 needs the same
// solver.
#include <Eigen/Core>
#include <vector>

#include "omni/core/assignment.hpp"
#include "omni/core/cuboid.hpp"
#include "omni/core/options.hpp"

namespace omni {

struct AssociationOptions {
  // m, > 0: a detection whose footprint centre lies within this of a track's predicted position
  // may take the track. A walking person moves 0.13 m a frame at 10 Hz, which the prediction
  // follows, and a DEM cluster's centre jitters by about 0.12 m per axis: 0.5 m holds a person,
  // while a wider gate lets tracks jump onto neighbouring clutter (0.8 m: lower MOTA on the
  // training seeds, docs/tracking.md).
  double gate_m = 0.5;
  // m, >= 0: so may one whose footprint (cuboid) lies within this of the predicted position, for
  // long objects whose visible part's centre moves as the view changes.
  double footprint_gate_m = 0.2;
  template <class V>
  void visit(V& v) {
    v("gate_m", gate_m, "m, > 0, centre distance gate from the predicted position");
    v("footprint_gate_m", footprint_gate_m, "m, >= 0, or footprint within this of the prediction");
  }
  void check() const;
};

// Reused buffers.
struct AssociationScratch {
  std::vector<double> cost;  // tracks x detections, column-major
  AssignmentScratch assignment;
};

// predicted: each track's predicted ground position; detections: each detection's footprint, all
// in one frame (m). The cost of a pair is the distance between the predicted position and the
// footprint's centre; a pair outside both gates may not be assigned. Sets track_to_det (per track,
// the detection index or -1).
void associate(const std::vector<Eigen::Vector2d>& predicted, const std::vector<Cuboid>& detections,
               const AssociationOptions& options, std::vector<int>& track_to_det,
               AssociationScratch& scratch);

}  // namespace omni
