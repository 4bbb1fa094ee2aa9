#pragma once
// Detection fusion (the paper, section V.C): the DEM's and the window detector's classified
// hypotheses become one list, one entry per object. Four named steps, each with its options
// (docs/fusion.md has what each one measured):
//
//   1. agv_pieces (off by default): a DEM hypothesis classified AGV absorbs the other DEM pieces
//      whose footprints come within agv_pieces.margin_m of its own (an AGV's load, mast and body
//      seen as separate clusters): one vehicle, one obstacle.
//   2. track_pieces: a track's footprint predicted to this frame (from the tracker, in the vehicle
//      frame), at least track_pieces.min_length_m long and of a voted class in
//      track_pieces.classes (AGV), owns the DEM pieces whose centres lie inside it (grown by
//      margin_m): two or more of them become one obstacle. People never own pieces (two people
//      side by side stay two).
//   3. iou: a DEM and a window hypothesis whose cuboids overlap by 3D IoU > iou.min_iou (or whose
//      ground-plane centres lie within iou.max_centre_m) are one obstacle; the one with the higher
//      classification probability is kept, source "both". Pairs are taken by decreasing IoU, then
//      increasing centre distance, one to one. A window hypothesis left unpaired joins the list
//      when it is classified pedestrian (iou.unpaired_window_pedestrians_only) and was placed by
//      stereo points, not by its ground fallback (iou.unpaired_window_needs_stereo).
//   4. people: two pedestrians of the list whose ground-plane centres lie within
//      people.max_centre_m, closer than two people can stand, are one person seen twice (a DEM
//      piece and a window hit the one-to-one pairing of step 3 left apart, or two window hits
//      NMS kept): the more probable one is kept, source "both" when the two came from different
//      detectors.
//
// Pieces classified pedestrian are never absorbed by steps 1 and 2. A merged obstacle's cuboid is
// the minimum-area rectangle (OpenCV minAreaRect) around the pieces' footprints and contours, from
// the floor to the highest top; its contour is their convex hull (OpenCV convexHull); its class
// and scores are those of its most probable piece (the owner's in step 1).
#include <string>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/detect/obstacle.hpp"

namespace omni {

struct FusionOptions {
  struct AgvPieces {
    // Off by default: with today's classifier, which takes rack faces for AGVs on the built-in
    // scenes, a false AGV swallows the objects beside it and the final list's all-obstacle recall
    // falls below the DEM's (docs/fusion.md, "What each step brings"). track_pieces, on the
    // voted AGV tracks, holds real vehicles together instead.
    bool enabled = false;
    double margin_m = 0.3;  // m, [0, 2]: footprint gap across which a piece joins the AGV
    double max_length_m = 4.0;  // m, > 0: a merge that would make the AGV longer is not made
    template <class V>
    void visit(V& v) {
      v("enabled", enabled, "merge the DEM pieces a classified AGV owns");
      v("margin_m", margin_m, "m, [0, 2], footprint gap across which a piece joins the AGV");
      v("max_length_m", max_length_m, "m, > 0, longest merged AGV");
    }
    void check() const;
  } agv_pieces;
  struct TrackPieces {
    bool enabled = true;
    double margin_m = 0.2;      // m, [0, 2]: the track footprint grown by this
    double min_length_m = 1.0;  // m, >= 0: shorter track footprints own no pieces
    double max_length_m = 4.0;  // m, > 0: a merge that would be longer is not made
    // The voted track classes that own pieces (class names; pedestrian is never one). Without a
    // classifier no track is an AGV, and a long "large obstacle" track (rack smear) would swallow
    // the people beside it.
    std::vector<std::string> classes = {"agv"};
    template <class V>
    void visit(V& v) {
      v("enabled", enabled, "merge the DEM pieces one track's predicted footprint owns");
      v("margin_m", margin_m, "m, [0, 2], the predicted footprint grown by this");
      v("min_length_m", min_length_m, "m, >= 0, shorter track footprints own no pieces");
      v("max_length_m", max_length_m, "m, > 0, longest merged obstacle");
      v("classes", classes, "voted track classes that own pieces: agv, large_obstacle, small_obstacle");
    }
    void check() const;
  } track_pieces;
  struct Iou {
    bool enabled = true;
    double min_iou = 0.5;  // (0, 1): cuboids overlapping more are one obstacle (the paper: 0.5)
    // m, >= 0 (0 = off): so are a DEM and a window hypothesis whose ground-plane centres lie
    // this close. The window's cuboid is a fixed 0.5 x 0.5 x 2 m box at the median of its
    // points; a person's DEM cluster is smaller and its centre 0.1-0.3 m away, where the IoU is
    // already below 0.3 (docs/fusion.md).
    double max_centre_m = 0.5;
    // A window hypothesis no DEM hypothesis took joins the list only when it is classified
    // pedestrian: the window detector proposes people, and what the classifier calls something
    // else is its false positive (the DEM proposes every other object). Off: every one joins.
    bool unpaired_window_pedestrians_only = true;
    // A window hypothesis no DEM hypothesis took joins the list only when its position came from
    // stereo points (not ground_fallback): with no points in its window and no DEM cluster at its
    // place, nothing but the window's appearance says an object stands there. Those are most
    // often hits on the vehicle's own body, whose pixels stereo masks out (docs/fusion.md).
    bool unpaired_window_needs_stereo = true;
    template <class V>
    void visit(V& v) {
      v("enabled", enabled, "fuse DEM and window hypotheses that overlap");
      v("unpaired_window_pedestrians_only", unpaired_window_pedestrians_only,
        "a window hypothesis without a DEM partner joins only when classified pedestrian");
      v("unpaired_window_needs_stereo", unpaired_window_needs_stereo,
        "a window hypothesis without a DEM partner joins only when placed by stereo points");
      v("min_iou", min_iou, "(0, 1), 3D IoU above which two hypotheses are one obstacle");
      v("max_centre_m", max_centre_m, "m, >= 0, or centres this close on the ground, 0 = off");
    }
    void check() const;
  } iou;
  struct People {
    bool enabled = true;
    // m, (0, 1]: two people's centres are at least a body's depth (about 0.3 m) apart even
    // shoulder to shoulder; pedestrian hypotheses closer than this are one person.
    double max_centre_m = 0.3;
    template <class V>
    void visit(V& v) {
      v("enabled", enabled, "pedestrians closer than max_centre_m are one person");
      v("max_centre_m", max_centre_m, "m, (0, 1], closer pedestrian centres are one person");
    }
    void check() const;
  } people;
  template <class V>
  void visit(V& v) {
    v("agv_pieces", agv_pieces);
    v("track_pieces", track_pieces);
    v("iou", iou);
    v("people", people);
  }
  void check() const {}
};

// A track's footprint predicted to the current frame (vehicle frame) and its class, for step 2.
struct TrackFootprint {
  Cuboid cuboid;
  ObjectClass cls = ObjectClass::kLargeObstacle;
};

// The probability of an obstacle's own class: scores[pedestrian] or scores[agv] for those classes,
// 1 - max(both) for the others; without scores 0 (a window hypothesis without a classifier has
// its model's pedestrian probability, a DEM one none).
double class_probability(const Obstacle& o);

// What the steps did this frame (counts), for the logs and the measurements.
struct FusionStats {
  int agv_absorbed = 0;    // DEM pieces absorbed by a classified AGV
  int track_absorbed = 0;  // DEM pieces absorbed into another under one track
  int iou_fused = 0;       // DEM-window pairs fused into one obstacle
  int people_merged = 0;   // pedestrians dropped as a closer one's duplicate
};

// Holds the per-frame buffers; one per pipeline.
class Fusion {
 public:
  explicit Fusion(const FusionOptions& options = {});
  // dem, window: the classified hypotheses; tracks: the predicted footprints (may be empty).
  // out: the fused list, ids 0..n-1; the DEM's obstacles (merged) first, then the window
  // hypotheses no DEM obstacle took. Reuses out's capacity.
  FusionStats fuse(const std::vector<Obstacle>& dem, const std::vector<Obstacle>& window,
                   const std::vector<TrackFootprint>& tracks, std::vector<Obstacle>& out);
  const FusionOptions& options() const { return options_; }

 private:
  void merge_group(const std::vector<int>& members, int owner, Obstacle& out) const;

  FusionOptions options_;
  std::vector<Obstacle> pieces_;
  std::vector<int> group_;      // per DEM piece: the index of the piece that absorbed it, or -1
  std::vector<int> members_;
  std::vector<int> order_;
  std::vector<int> window_taken_;
  std::vector<char> dropped_;  // step 4: per obstacle of the list, dropped as a duplicate
  std::vector<ObjectClass> owner_classes_;  // track_pieces.classes
};

}  // namespace omni
