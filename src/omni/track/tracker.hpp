#pragma once
// The multi-object tracker (the paper, section IV): every obstacle keeps an identity from frame to
// frame and gets a ground velocity. It takes any obstacle list, whatever detector or fusion made
// it.
//
// Per frame: the ego pose maps the obstacles into the world frame; each track's Kalman filter
// predicts to the frame's time; detections are associated one to one with the predictions
// (association.hpp); for each associated pair ICP between the track's previous contour and the
// detection's contour gives the motion (icp.hpp; centroid motion when a contour is too small or
// ICP fails), which with the detection's position updates the filter (kalman.hpp). Unassociated
// detections start tentative tracks; tracks confirm after confirm_hits hits, coast through up to
// max_misses consecutive misses and are then deleted. The output, in the vehicle frame, is the
// input list with each obstacle's track id, velocity, speed, heading, age, state and motion
// source filled in, followed by the coasting tracks that are still reported.
//
// Without a pose (or after a jump in pose or time no vehicle makes) the tracks are reset; without
// poses the ego is taken as standing still (world = vehicle frame).
#include <Eigen/Core>
#include <cstdint>
#include <string_view>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/core/rigid3.hpp"
#include "omni/detect/fusion.hpp"
#include "omni/detect/obstacle.hpp"
#include "omni/track/association.hpp"
#include "omni/track/class_vote.hpp"
#include "omni/track/edge_motion.hpp"
#include "omni/track/footprint_split.hpp"
#include "omni/track/icp.hpp"
#include "omni/track/kalman.hpp"

namespace omni {

enum class TrackState { kTentative, kConfirmed, kCoasting };
std::string_view track_state_name(TrackState s);  // "tentative", "confirmed", "coasting"

// Where this frame's motion measurement of a track came from.
// kEdge: a long footprint's near edges (edge_motion.hpp).
enum class MotionSource { kNone, kIcp, kCentroid, kEdge };
std::string_view motion_source_name(MotionSource s);  // "none", "icp", "centroid", "edge"

// Detections whose footprint reaches the edge of what the detector sees (Obstacle::clipped: a
// DEM cluster cut by the classified region's outer edge). Their visible part's centre is not the
// object's, and the region moves with the vehicle, so the centre of a standing object cut by it
// moves with the ego (a rack beside the path gets the ego's speed). Such a detection gives no
// motion measurement (nor does the first whole one after it: the contour it would be compared
// with was cut), and its centre updates the position only loosely; the first whole detection
// after clipped ones moves the position to its centre without touching the velocity.
struct ClippedOptions {
  bool enabled = true;  // off: clipped detections count as whole ones
  // m, >= 0: the position noise of a clipped detection's centre (0: the position is not updated
  // by it; the track keeps its prediction).
  double position_sigma_m = 0.0;
  // Pedestrian detections (single-frame class) too. Off: a person is about 0.5 m across, so a cut
  // moves their centre little, while people walking in across the area's edge need their motion
  // (and their track) from the first frames.
  bool pedestrians = false;
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "clipped detections give no motion and update the position loosely");
    v("pedestrians", pedestrians, "pedestrian detections too (off: they count as whole)");
    v("position_sigma_m", position_sigma_m,
      "m, >= 0, a clipped detection's position noise, 0 = the prediction is kept");
  }
  void check() const;
};

// Merges split (docs/tracking.md, step 3, "Merges"): one detection whose footprint holds the
// predictions of several reported tracks that are no duplicates (the merge rule of
// merge_hold_frames) is cut among them (footprint_split.hpp), each track measured on its piece,
// instead of holding them all on their predictions.
struct MergeSplitOptions {
  // Off by default: on the training and validation seeds it raised the pedestrian ID switches
  // and lowered MOTA (docs/tracking.md, "Merges"); on: merged detections are split, not held.
  bool enabled = false;
  // [1, 1000]: a track is measured on pieces through at most this many consecutive frames; then
  // the merge is held or taken whole, as without the split (two tracks that stay on one object's
  // cluster for so long are most likely pieces of it, not two objects).
  int max_frames = 20;
  // m^2, >= 0: a split that leaves a track a smaller piece is not made (its prediction lies at
  // the cluster's edge: the cluster is most likely one object; the merge is held instead).
  double min_piece_area_m2 = 0.04;
  // m, >= 0: two tracks both measured on pieces in their last frame are duplicates only when
  // closer than this (duplicate_distance_m otherwise): the cut gives each piece a share of the
  // gap between the objects and the stereo smear, which pulls the pieces' centres towards each
  // other, so the duplicate rule would demote one of two people in a queue.
  double duplicate_distance_m = 0.3;
  // A piece of an extended object (EdgeMotionOptions: a long footprint) measures its motion like
  // a whole detection. Off: position only; its contour ends at the cut, which moves with the
  // other tracks' predictions, so neither its near edges nor its centre follow the object.
  bool long_piece_motion = false;
  // [0, 100]: at most this many of a split's tracks may have a voted class other than
  // pedestrian. Two tracks on one AGV or rack (its clusters taking turns) would otherwise split
  // its cluster between them frame after frame, and push their pieces onto a person beside it.
  int max_other_tracks = 1;
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "cut a detection holding several tracks' predictions among them");
    v("max_frames", max_frames, "[1, 1000], consecutive frames a track is measured on pieces");
    v("min_piece_area_m2", min_piece_area_m2, "m^2, >= 0, smallest piece a split may leave a track");
    v("duplicate_distance_m", duplicate_distance_m,
      "m, >= 0, duplicate distance of two tracks both on pieces in their last frame");
    v("long_piece_motion", long_piece_motion,
      "a long object's piece measures motion (off: position only)");
    v("max_other_tracks", max_other_tracks,
      "[0, 100], tracks of a split not voted pedestrian, at most");
  }
  void check() const;
};

struct TrackerOptions {
  AssociationOptions association;
  // Associate the reported (confirmed, coasting) tracks first and the tentative ones with the
  // detections left, rather than all tracks at once: a new track on clutter never takes an
  // established track's detection (docs/tracking-history.md, "The cascade", has what it measured).
  bool cascade = true;
  IcpOptions icp;
  // Long footprints' motion from their near edges where ICP fails, clipped ones included.
  EdgeMotionOptions edge;
  KalmanOptions kalman;
  int confirm_hits = 3;          // [1, 100]: hits (frames with a detection) to confirm a track
  int tentative_max_misses = 0;  // [0, 100]: a tentative track dies after more misses than this
  // [0, 1000]: a confirmed track coasts through this many misses (2 s at 10 Hz) before it is
  // deleted: a person hidden behind another, an AGV or the ego's body takes back their track
  // (with the widened gate, association.coast_gate_growth_mps) instead of starting a new one.
  int max_misses = 20;
  // [0, max_misses]: coasting tracks are reported (in the output list) through this many misses.
  // A coasting track bridges a one-frame miss; one reported longer is mostly a false positive
  // (an object that left or a piece that merged back): 1 beat 2 and 3 on the training seeds.
  int report_coast_frames = 1;
  // m, > 0: an ICP motion farther than this from the centroid motion is not trusted (centroid
  // used instead): ICP locked onto a wrong alignment.
  double icp_max_disagreement_m = 0.3;
  // ICP starts from the track's predicted motion (constant velocity since its last detection)
  // instead of the centroid offset, which is biased when the visible part of an object grows or
  // shrinks (an AGV coming into view: its centroid stands still while it drives). Off by default:
  // it worsens the pedestrian velocities on occlusion and the held-out seeds and, with the merge
  // hold, no longer helps warehouse-busy's AGVs (docs/tracking.md, Current figures).
  bool icp_from_prediction = false;
  // m/s, > 0: a motion measurement implying a faster object is an outlier (an association or a
  // cluster that split or merged, not motion): only the position updates the filter, motion
  // "none". Nothing in a warehouse moves faster than a forklift's ~4 m/s.
  double max_speed_mps = 4.0;
  // m, >= 0 (0 = off): two reported tracks closer than this are one object seen twice (a person
  // or an AGV split into two clusters, one of them coasting): the one with fewer hits goes back
  // to tentative, and a tentative track is confirmed only this far from every reported track.
  // It keeps its id and stays in the output, as tentative.
  double duplicate_distance_m = 0.5;
  // m/s, > 0: ... and only when their velocities differ by at most this (or one has none yet): the
  // two pieces of one object move together, while two people who pass each other within
  // duplicate_distance_m walk different ways and keep both their tracks.
  double duplicate_max_velocity_difference_mps = 1.0;
  // [0, 100] (0 = off): a merge, one detection whose footprint holds the predictions of two
  // reported tracks that are no duplicates (two people walking side by side whose clusters merged,
  // two AGVs that meet): through up to this many frames neither track is updated by it (its centre
  // lies between the objects and would drag both). Both keep their predictions and stay alive, the
  // one that took the detection as it, the other reported at its prediction (as coasting); when
  // the cluster splits again each takes back its own part. A track must have been detected (or
  // held) in the frame before to be held.
  int merge_hold_frames = 3;
  MergeSplitOptions split;  // merges cut among their tracks rather than held
  double max_pose_jump_m = 2.0;     // m, > 0: a larger ego translation in one frame resets tracks
  double max_pose_jump_deg = 45.0;  // deg, > 0: the same for the ego's yaw
  double max_frame_gap_s = 1.0;     // s, > 0: a larger gap between frames (or none) resets tracks
  int history_length = 100;         // [1, 10000]: frames of trail and class history per track
  ClippedOptions clipped;  // detections cut by the edge of what the detector sees
  // The class vote over each track's history (class_vote.hpp): apply_class_vote after update.
  ClassVoteOptions vote;
  template <class V>
  void visit(V& v) {
    v("association", association);
    v("cascade", cascade, "associate reported tracks before tentative ones");
    v("icp", icp);
    v("edge", edge);
    v("kalman", kalman);
    v("confirm_hits", confirm_hits, "[1, 100], hits to confirm a track");
    v("tentative_max_misses", tentative_max_misses, "[0, 100], misses a tentative track survives");
    v("max_misses", max_misses, "[0, 1000], misses a confirmed track coasts through");
    v("report_coast_frames", report_coast_frames,
      "[0, max_misses], misses through which a coasting track is still reported");
    v("icp_max_disagreement_m", icp_max_disagreement_m,
      "m, > 0, ICP motion this far from the centroid motion is rejected");
    v("icp_from_prediction", icp_from_prediction,
      "ICP starts from the predicted motion, not the centroid offset");
    v("max_speed_mps", max_speed_mps, "m/s, > 0, faster motion measurements are outliers");
    v("duplicate_distance_m", duplicate_distance_m,
      "m, >= 0, a reported track this close to one with more hits is a duplicate, 0 = off");
    v("duplicate_max_velocity_difference_mps", duplicate_max_velocity_difference_mps,
      "m/s, > 0, and with a velocity at most this different");
    v("merge_hold_frames", merge_hold_frames,
      "[0, 100], frames two tracks sharing one merged detection are held on their predictions");
    v("split", split);
    v("max_pose_jump_m", max_pose_jump_m, "m, > 0, ego translation in one frame that resets");
    v("max_pose_jump_deg", max_pose_jump_deg, "deg, > 0, ego rotation in one frame that resets");
    v("max_frame_gap_s", max_frame_gap_s, "s, > 0, time gap between frames that resets");
    v("history_length", history_length, "[1, 10000], frames of trail and class history kept");
    v("clipped", clipped);
    v("vote", vote);
  }
  void check() const;
};

struct TrailPoint {
  std::int64_t timestamp_ns = 0;
  Eigen::Vector2d world = Eigen::Vector2d::Zero();  // filtered position, m, world frame
};

struct Track {
  std::int64_t id = 0;
  TrackState state = TrackState::kTentative;
  int age = 0;     // frames since the track started, this one included
  int hits = 0;    // frames with a detection
  int misses = 0;  // consecutive frames without one
  int held = 0;    // consecutive frames held through a merge (merge_hold_frames)
  int split = 0;   // consecutive frames measured on a piece of a split detection (MergeSplitOptions)
  MotionSource motion = MotionSource::kNone;  // this frame's motion measurement
  ConstantVelocityKalman filter;              // world frame
  bool has_velocity = false;                  // a motion measurement has been filtered in
  // The last detection: its time, measured centre and contour (world frame, m), its yaw in the
  // world (rad) and the obstacle itself (vehicle frame of its frame), for coasting output.
  std::int64_t last_hit_ns = 0;
  Eigen::Vector2d last_centre = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> contour;
  double last_yaw = 0;
  Obstacle last;
  // The detections' classes, oldest first (at most history_length): a later stage votes over it.
  std::vector<ObjectClass> class_history;
  std::vector<TrailPoint> trail;  // filtered positions, oldest first (at most history_length)
};

// What update() did with the frame's pose.
enum class PoseEvent {
  kOk,         // tracked in the world frame
  kNoPose,     // no pose: the ego taken as standing still (world = vehicle frame)
  kPoseJump,   // the pose jumped (max_pose_jump_m / deg): tracks reset
  kTimeGap,    // time went backwards or jumped (max_frame_gap_s): tracks reset
  kPoseLost,   // poses stopped or started mid-sequence: tracks reset
};

class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options = {});

  // Tracks one frame's obstacles (vehicle frame): fills in their tracking fields and appends the
  // coasting tracks still reported. world_from_vehicle: the ego pose, nullptr when there is none.
  // Never throws on any input; allocates only when tracks, contours or histories grow and for the
  // coasting tracks it appends.
  PoseEvent update(std::int64_t timestamp_ns, const Rigid3* world_from_vehicle,
                   std::vector<Obstacle>& obstacles);
  // Drops all tracks (ids keep counting up, so an id is never reused).
  void reset();
  // Before update() of the next frame: each reported (confirmed or coasting) track's last
  // footprint moved to its constant-velocity prediction at timestamp_ns, in the vehicle frame of
  // world_from_vehicle (nullptr: no pose, world = vehicle frame), with its voted class; for
  // fusion (detect/fusion.hpp, track_pieces). Empty when update() would reset the tracks (a pose
  // that appears or vanishes, a time gap). Never throws; reuses out's capacity.
  void predicted_footprints(std::int64_t timestamp_ns, const Rigid3* world_from_vehicle,
                            std::vector<TrackFootprint>& out) const;

  const TrackerOptions& options() const { return options_; }
  const std::vector<Track>& tracks() const { return tracks_; }
  // The pose of the last frame (identity without poses).
  const Rigid3& world_from_vehicle() const { return world_from_vehicle_; }
  // Counters over the run: frames without a pose, resets (jumps, gaps, lost poses).
  std::int64_t frames_without_pose() const { return frames_without_pose_; }
  std::int64_t resets() const { return resets_; }

 private:
  PoseEvent check_pose(std::int64_t timestamp_ns, const Rigid3* pose);
  void fill_output(const Track& t, Obstacle& o) const;
  bool near_reported(const Track& t) const;  // a reported track's duplicate (duplicate_distance_m)
  bool duplicates(const Track& a, const Track& b) const;
  // Whether this frame's detection of reported track a is one cluster over a and b: b is
  // reported, got no detection and was detected (or held) in the frame before, the predictions
  // of both lie within association.footprint_gate_m of the detection's footprint, and they are
  // no duplicates.
  bool merged_into(std::size_t a, std::size_t b) const;
  void demote_duplicates();
  // Cuts the detections that hold several reported tracks' predictions among them (split):
  // appends the pieces to obstacles and the per-detection buffers.
  void split_merges(std::vector<Obstacle>& obstacles);
  void to_world(const Obstacle& o, std::size_t i);  // world_cuboids_[i], world_contours_[i]

  TrackerOptions options_;
  std::vector<Track> tracks_;
  std::int64_t next_id_ = 0;
  std::int64_t last_ns_ = 0;
  bool started_ = false, had_pose_ = false;
  Rigid3 world_from_vehicle_, vehicle_from_world_;
  std::int64_t frames_without_pose_ = 0, resets_ = 0;
  // Per-frame buffers.
  std::vector<Eigen::Vector2d> predicted_;
  std::vector<Cuboid> world_cuboids_;
  std::vector<std::vector<Eigen::Vector2d>> world_contours_;
  std::vector<int> track_to_det_, det_to_track_;
  std::vector<char> held_;  // per track: held through a merge this frame
  std::vector<char> split_;  // per track: measured on a piece of a split detection this frame
  std::vector<SplitSeed> seeds_;
  std::vector<int> seed_tracks_;
  std::vector<FootprintPiece> pieces_;
  std::vector<int> round_tracks_, round_dets_, round_match_;
  std::vector<Eigen::Vector2d> round_predicted_, round_last_centres_;
  std::vector<double> round_missed_;
  std::vector<ObjectClass> round_track_classes_, round_det_classes_;
  std::vector<Cuboid> round_cuboids_;
  AssociationScratch association_;
  IcpScratch icp_;
};

}  // namespace omni
