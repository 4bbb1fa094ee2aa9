#pragma once
// Track-to-detection association: a gated cost between each track's predicted position (and its
// last detected centre) and each detection's footprint, then a one-to-one minimum-cost
// assignment in which leaving a track unassigned costs its whole gate.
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
  // m/s, >= 0: a track that missed detections widens both gates by this much per second missed
  // (the time since its last detection less one frame), up to max_gate_m: its prediction's error
  // grows with the velocity error while it coasts, and a person who reappears after an occlusion
  // or a merge with a neighbour's cluster should take back the track's id, not start a new one.
  double coast_gate_growth_mps = 1.0;
  double max_gate_m = 1.5;  // m, >= gate_m: the widest centre gate of a coasting track
  // Through the widened part of its gates a track takes only a detection of its own (voted) class:
  // a hidden person's track would otherwise grab the rack or AGV piece beside them and follow it.
  bool coast_gate_same_class = true;
  // Off (the default): two rounds, the plain gates for every track, then the widened gates for
  // the tracks that missed frames on the detections left (a matching cascade by time since the
  // last detection); in each a track left unassigned costs its whole gate (centre plus footprint
  // gate), the largest cost of a pair, so the assignment takes one close pair rather than a chain
  // of far ones. On: one assignment over all gates that first maximises the number of pairs (the
  // plain Hungarian rule), which lets a chain of gate-edge pairs win over a close pair: a coasting
  // track takes a person's detection, whose own track moves onto their neighbour's detection,
  // whose track takes a scrap (an identity swap between people walking side by side).
  bool max_pairs = false;
  // A detection may also take a track through the same gates around the track's last detected
  // centre (the object stopped or turned back since), at the cost of its distance from that
  // centre plus last_centre_penalty_m. The constant-velocity prediction overshoots a person who
  // turns round within a frame (the simulator's people reverse from 1.5 to -1.5 m/s at once: the
  // prediction is 0.3 m off after one frame, 0.6 m after two) and the track is lost and replaced
  // by a new one while the person stands where they were last seen.
  bool last_centre_gate = true;
  double last_centre_penalty_m = 0.1;  // m, >= 0: added to the distance from the last centre
  // Through the last-centre gates a track voted pedestrian takes only a pedestrian detection: a
  // person who stopped is still seen as a person, while a person's track that coasts past a
  // hidden stretch would take the AGV or rack piece beside the spot where they were last seen
  // (an AGV's track keeps the gate for any class: its pieces are often classified large
  // obstacle).
  bool last_centre_same_class = true;
  // m, >= 0: added to the cost of a pair whose detection's class differs from the track's voted
  // class (0 = off): a clutter track beside a person whose own prediction lags should not take
  // the person's detection on a tie.
  double class_mismatch_penalty_m = 0.1;
  // The footprint gate (footprint_gate_m, widened or not, around the prediction or the last
  // centre) holds for tracks voted pedestrian too. Off: a pedestrian track takes detections
  // through its centre gates only. A person is small, so the footprint gate adds nothing for
  // their own detections; what it adds is the long cluster beside them (an AGV's flank, a rack
  // piece, the pieces of the cluster the ego's body cuts), which a coasting person's track took
  // and followed away.
  bool footprint_gate_pedestrians = false;
  template <class V>
  void visit(V& v) {
    v("gate_m", gate_m, "m, > 0, centre distance gate from the predicted position");
    v("footprint_gate_m", footprint_gate_m, "m, >= 0, or footprint within this of the prediction");
    v("coast_gate_growth_mps", coast_gate_growth_mps,
      "m/s, >= 0, gate widening per second since a track's last detection (less one frame)");
    v("max_gate_m", max_gate_m, "m, >= gate_m, widest centre gate of a coasting track");
    v("coast_gate_same_class", coast_gate_same_class,
      "the widened gates take only a detection of the track's class");
    v("last_centre_gate", last_centre_gate,
      "the gates also hold around a track's last detected centre (a stop or turn)");
    v("last_centre_same_class", last_centre_same_class,
      "a pedestrian track's last-centre gates take only a pedestrian detection");
    v("last_centre_penalty_m", last_centre_penalty_m,
      "m, >= 0, added to a pair's cost through the last-centre gates");
    v("class_mismatch_penalty_m", class_mismatch_penalty_m,
      "m, >= 0, added to a pair's cost when the detection's class is not the track's, 0 = off");
    v("footprint_gate_pedestrians", footprint_gate_pedestrians,
      "tracks voted pedestrian may take detections through the footprint gate too");
    v("max_pairs", max_pairs,
      "the assignment maximises the number of pairs first (off: an unassigned track costs its "
      "gate)");
  }
  void check() const;
};

// Reused buffers.
struct AssociationScratch {
  std::vector<double> cost;  // tracks x detections (and unassigned columns), column-major
  AssignmentScratch assignment;
  std::vector<int> rows, cols, round_match;  // a round's tracks, detections and assignment
  std::vector<char> taken;
};

// predicted: each track's predicted ground position; detections: each detection's footprint, all
// in one frame (m). The cost of a pair is the distance between the predicted position and the
// footprint's centre (without max_pairs, for a pair within the footprint gate only: the centre
// gate plus the footprint's distance); a pair outside both gates may not be assigned. missed_s: per
// track, the time (s) it has gone undetected beyond one frame, which widens its gates
// (coast_gate_growth_mps); empty: all 0. track_classes (voted) and detection_classes (both or
// neither): for coast_gate_same_class and class_mismatch_penalty_m. last_centres: per track, its
// last detected centre (m), for last_centre_gate; empty: none. Sets track_to_det (per track, the
// detection index or -1).
void associate(const std::vector<Eigen::Vector2d>& predicted, const std::vector<Cuboid>& detections,
               const AssociationOptions& options, std::vector<int>& track_to_det,
               AssociationScratch& scratch, const std::vector<double>& missed_s = {},
               const std::vector<ObjectClass>& track_classes = {},
               const std::vector<ObjectClass>& detection_classes = {},
               const std::vector<Eigen::Vector2d>& last_centres = {});

}  // namespace omni
