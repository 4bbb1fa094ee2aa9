#pragma once
// Tracking evaluation against simulator ground truth (docs/evaluation.md, section Tracking):
// CLEAR-MOT (Bernardin & Stiefelhagen 2008: MOTA, MOTP, ID switches; with fragmentations and
// mostly tracked / partially tracked / mostly lost after Li et al. 2009), IDF1 with IDP and IDR
// (Ristani et al. 2016) and the velocity and heading error against the GT velocities, per source
// and per row (all obstacles; pedestrians), with the detection evaluation's matching rule
// (eval/detection.hpp: which GT objects count, which pairs may match, what is ignored).
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/eval/detection.hpp"

namespace omni {

struct TrackingEvalOptions {
  // Tracked predictions (a non-empty track_state) count only in these states; untracked ones
  // (a detector's hypotheses) always count. A tentative track is a detection not yet confirmed.
  std::vector<std::string> track_states = {"confirmed", "coasting"};
  double mostly_tracked = 0.8;  // (0, 1]: a GT track matched in at least this share is mostly tracked
  double mostly_lost = 0.2;     // [0, mostly_tracked): in at most this share, mostly lost
  // m/s: the speeds of the GT pedestrians whose velocity error is measured (walking people).
  std::array<double, 2> pedestrian_speed_mps{0.8, 1.8};
  double agv_min_speed_mps = 0.2;  // m/s, >= 0: a GT AGV at least this fast is moving
  // m/s, > 0: a GT object slower than this stands still; the speeds the tracker gives standing
  // objects (and the structure under a prediction) are measured (MotRow::static_speed).
  double static_max_speed_mps = 0.1;
  template <class V>
  void visit(V& v) {
    v("track_states", track_states, "track states counted (confirmed, coasting, tentative)");
    v("mostly_tracked", mostly_tracked, "(0, 1], share of frames matched: mostly tracked");
    v("mostly_lost", mostly_lost, "[0, mostly_tracked), share at most: mostly lost");
    v("pedestrian_speed_mps", pedestrian_speed_mps, "m/s, [min, max] walking speed measured");
    v("agv_min_speed_mps", agv_min_speed_mps, "m/s, >= 0, a moving AGV");
    v("static_max_speed_mps", static_max_speed_mps, "m/s, > 0, a slower GT object stands still");
  }
  void check() const;
};

// Velocity and heading error of matched predictions against their GT objects' velocities.
struct VelocityErrors {
  std::vector<double> speed_error_mps;    // |v_pred - v_gt| per matched pair with an estimate
  std::vector<double> heading_error_deg;  // |angle(v_pred) - angle(v_gt)|, [0, 180]
  std::int64_t without_estimate = 0;      // matched pairs whose prediction had no velocity (NaN)
  double rmse_mps() const;
  double p95_mps() const;
  double heading_rmse_deg() const;
  double heading_p95_deg() const;
};

// The speed the tracker gives objects that stand still (ideally 0).
struct StaticSpeeds {
  std::vector<double> speed_mps;      // |v_pred| per pair with an estimate
  std::int64_t without_estimate = 0;  // pairs whose prediction had no velocity (NaN)
  double rms_mps() const;
  double p95_mps() const;
};

struct MotCounts {
  std::int64_t gt = 0;  // counted GT objects over all frames (GT detections)
  std::int64_t tp = 0, fp = 0, fn = 0, ignored = 0;
  std::int64_t id_switches = 0, fragmentations = 0;
  double distance_sum_m = 0;  // over the true positives
  std::int64_t gt_tracks = 0, mostly_tracked = 0, partially_tracked = 0, mostly_lost = 0;
  std::int64_t idtp = 0, idfp = 0, idfn = 0;
  // NaN when undefined (no GT, no match).
  double mota() const;  // 1 - (fn + fp + id_switches) / gt
  double motp_m() const;  // mean centre distance of the true positives, m
  double idf1() const;  // 2 idtp / (2 idtp + idfp + idfn)
  double idp() const;   // idtp / (idtp + idfp)
  double idr() const;   // idtp / (idtp + idfn)
};

// One ID switch: the GT object was matched to track `to` in `frame`, having last been matched to
// track `from` (in frame `last_frame`).
struct IdSwitch {
  std::int64_t frame = 0, last_frame = 0, gt_id = 0, from = 0, to = 0;
};

struct MotRow {
  MotCounts counts;
  std::vector<IdSwitch> id_switches;  // in frame order, counts.id_switches of them
  // "pedestrian": GT pedestrians walking at pedestrian_speed_mps; "agv": moving GT AGVs (the all
  // row only).
  std::map<std::string, VelocityErrors> velocity;
  // All row only, by GT class name: the speeds of the predictions matched to a counted GT object
  // slower than static_max_speed_mps, and ("structure") of those matched to nothing whose centre
  // lies on a structure footprint (a rack or wall piece; structure stands still).
  std::map<std::string, StaticSpeeds> static_speed;
};

struct TrackingSourceResult {
  bool class_aware = true;  // false: the pedestrian row used the class-agnostic rule
  std::int64_t frames = 0;
  MotRow all, pedestrian;
};

struct TrackingReport {
  std::int64_t frames = 0;
  std::vector<std::string> track_states;
  double static_max_speed_mps = 0.1;  // TrackingEvalOptions' (what static_speed counted)
  std::map<std::string, TrackingSourceResult> sources;  // "fused", "dem", "window", ...
};

// A source is scored like the detection evaluation's rows; its pedestrian row is class-agnostic
// when it is listed in o.class_agnostic_sources or labelled no prediction `pedestrian` in any
// frame (a list without classes: a track on another object is ignored). Frames are those in both
// lists, in frame order; a prediction's identity is its `id`.
TrackingReport evaluate_tracking(const std::vector<GtFrame>& gt, const std::vector<ResultFrame>& pred,
                                 const EvalOptions& o, const TrackingEvalOptions& t = {});

nlohmann::json to_json(const TrackingReport& r);
std::string format_tracking(const TrackingReport& r);

}  // namespace omni
