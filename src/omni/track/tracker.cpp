#include "omni/track/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

namespace omni {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double yaw_of(const Rigid3& r) { return std::atan2(r.rotation()(1, 0), r.rotation()(0, 0)); }

double wrap_angle(double a) { return std::remainder(a, 2 * std::numbers::pi); }

Eigen::Vector2d apply(const Rigid3& t, const Eigen::Vector2d& p) {
  return (t * Eigen::Vector3d(p.x(), p.y(), 0)).head<2>();
}

Eigen::Vector2d rotate(const Rigid3& t, const Eigen::Vector2d& v) {
  return t.rotate(Eigen::Vector3d(v.x(), v.y(), 0)).head<2>();
}

// Appends to a history capped at n entries (oldest dropped; no allocation once at capacity).
template <class T>
void push_capped(std::vector<T>& h, const T& x, int n) {
  if (int(h.size()) >= n) {
    std::rotate(h.begin(), h.begin() + (int(h.size()) - n + 1), h.end());
    h.resize(n - 1);
  }
  h.push_back(x);
}

// A near-edge motion (edge_motion.hpp) usable as a measurement over `since` seconds: at least
// one axis from a near edge, none faster than max_speed_mps (a piece that split or merged).
bool edge_usable(const EdgeMotion& m, double since, double max_speed_mps) {
  if (!(since > 0) || !(m.from_edge[0] || m.from_edge[1])) return false;
  for (int k = 0; k < 2; ++k)
    if (m.measured[k] && !(std::abs(m.motion[k]) <= max_speed_mps * since)) return false;
  return true;
}

// Feeds each measured axis of m to the filter as a velocity along it: noise edge_sigma (m/s) for
// a near edge's, midpoint_sigma for a span midpoint's (as noisy as a centroid motion).
void update_edge_velocity(ConstantVelocityKalman& f, const EdgeMotion& m, double since,
                          double edge_sigma, double midpoint_sigma) {
  for (int k = 0; k < 2; ++k)
    if (m.measured[k])
      f.update_velocity_along(m.axis[k], m.motion[k] / since, m.from_edge[k] ? edge_sigma : midpoint_sigma);
}

}  // namespace

std::string_view track_state_name(TrackState s) {
  switch (s) {
    case TrackState::kTentative: return "tentative";
    case TrackState::kConfirmed: return "confirmed";
    case TrackState::kCoasting: return "coasting";
  }
  return "tentative";
}

std::string_view motion_source_name(MotionSource s) {
  switch (s) {
    case MotionSource::kNone: return "none";
    case MotionSource::kIcp: return "icp";
    case MotionSource::kCentroid: return "centroid";
    case MotionSource::kEdge: return "edge";
  }
  return "none";
}

void ClippedOptions::check() const {
  require(position_sigma_m >= 0, "position_sigma_m", "a distance >= 0 (m)");
}

void MergeSplitOptions::check() const {
  require(max_frames >= 1 && max_frames <= 1000, "max_frames", "an integer in [1, 1000]");
  require(min_piece_area_m2 >= 0, "min_piece_area_m2", "an area >= 0 (m^2)");
  require(duplicate_distance_m >= 0, "duplicate_distance_m", "a distance >= 0 (m)");
  require(max_other_tracks >= 0 && max_other_tracks <= 100, "max_other_tracks",
          "an integer in [0, 100]");
}

void TrackerOptions::check() const {
  require(confirm_hits >= 1 && confirm_hits <= 100, "confirm_hits", "an integer in [1, 100]");
  require(tentative_max_misses >= 0 && tentative_max_misses <= 100, "tentative_max_misses",
          "an integer in [0, 100]");
  require(max_misses >= 0 && max_misses <= 1000, "max_misses", "an integer in [0, 1000]");
  require(report_coast_frames >= 0 && report_coast_frames <= max_misses, "report_coast_frames",
          "an integer in [0, max_misses]");
  require(icp_max_disagreement_m > 0, "icp_max_disagreement_m", "a positive distance (m)");
  require(max_speed_mps > 0, "max_speed_mps", "a positive speed (m/s)");
  require(duplicate_distance_m >= 0, "duplicate_distance_m", "a distance >= 0 (m)");
  require(duplicate_max_velocity_difference_mps > 0, "duplicate_max_velocity_difference_mps",
          "a positive speed (m/s)");
  require(merge_hold_frames >= 0 && merge_hold_frames <= 100, "merge_hold_frames",
          "an integer in [0, 100]");
  require(max_pose_jump_m > 0, "max_pose_jump_m", "a positive distance (m)");
  require(max_pose_jump_deg > 0, "max_pose_jump_deg", "a positive angle (deg)");
  require(max_frame_gap_s > 0, "max_frame_gap_s", "a positive time (s)");
  require(history_length >= 1 && history_length <= 10000, "history_length",
          "an integer in [1, 10000]");
}

Tracker::Tracker(const TrackerOptions& options) : options_(options) { check_options(options_); }

void Tracker::reset() {
  tracks_.clear();
  started_ = false;
}

PoseEvent Tracker::check_pose(std::int64_t timestamp_ns, const Rigid3* pose) {
  const bool has_pose = pose != nullptr;
  PoseEvent event = has_pose ? PoseEvent::kOk : PoseEvent::kNoPose;
  const Rigid3 current = has_pose ? *pose : Rigid3::identity();
  if (!has_pose) ++frames_without_pose_;
  if (started_) {
    const double dt = (timestamp_ns - last_ns_) * 1e-9;
    bool reset_now = false;
    if (has_pose != had_pose_) {
      event = PoseEvent::kPoseLost;
      reset_now = true;
    } else if (!(dt > 0) || dt > options_.max_frame_gap_s) {
      event = PoseEvent::kTimeGap;
      reset_now = true;
    } else if (has_pose) {
      const double jump = (current.translation() - world_from_vehicle_.translation()).head<2>().norm();
      const double turn = std::abs(wrap_angle(yaw_of(current) - yaw_of(world_from_vehicle_)));
      if (jump > options_.max_pose_jump_m || turn > options_.max_pose_jump_deg * std::numbers::pi / 180) {
        event = PoseEvent::kPoseJump;
        reset_now = true;
      }
    }
    if (reset_now) {
      reset();
      ++resets_;
    }
  }
  world_from_vehicle_ = current;
  vehicle_from_world_ = current.inverse();
  had_pose_ = has_pose;
  return event;
}

PoseEvent Tracker::update(std::int64_t timestamp_ns, const Rigid3* pose,
                          std::vector<Obstacle>& obstacles) {
  const PoseEvent event = check_pose(timestamp_ns, pose);
  const double dt = started_ ? (timestamp_ns - last_ns_) * 1e-9 : 0.0;
  started_ = true;
  last_ns_ = timestamp_ns;
  const TrackerOptions& o = options_;
  const double ego_yaw = yaw_of(world_from_vehicle_);

  // The detections in the world frame (split pieces are made below, never taken as input).
  std::size_t n = obstacles.size();
  for (Obstacle& ob : obstacles) ob.split = false;
  world_cuboids_.resize(n);
  if (world_contours_.size() < n) world_contours_.resize(n);
  for (std::size_t i = 0; i < n; ++i) to_world(obstacles[i], i);

  // Predict, then associate.
  predicted_.resize(tracks_.size());
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    tracks_[t].filter.predict(dt, o.kalman);
    predicted_[t] = tracks_[t].filter.position();
  }
  // With the cascade in two rounds: the reported (confirmed, coasting) tracks first, then the
  // tentative ones on the detections left, so that a new track on clutter never takes an
  // established track's detection.
  track_to_det_.assign(tracks_.size(), -1);
  det_to_track_.assign(n, -1);
  for (int round = o.cascade ? 0 : 2; round < (o.cascade ? 2 : 3); ++round) {
    // Round 0: reported tracks; 1: tentative ones; 2 (without the cascade): all at once.
    round_tracks_.clear();
    round_predicted_.clear();
    round_missed_.clear();
    round_track_classes_.clear();
    round_last_centres_.clear();
    for (std::size_t t = 0; t < tracks_.size(); ++t)
      if (round == 2 || (tracks_[t].state == TrackState::kTentative) == (round == 1)) {
        round_tracks_.push_back(int(t));
        round_predicted_.push_back(predicted_[t]);
        round_last_centres_.push_back(tracks_[t].last_centre);
        // Time undetected beyond this frame's step, which widens the track's gates.
        round_missed_.push_back(std::max(0.0, (timestamp_ns - tracks_[t].last_hit_ns) * 1e-9 - dt));
        round_track_classes_.push_back(tracks_[t].class_history.empty()
                                           ? tracks_[t].last.cls
                                           : voted_class(tracks_[t].class_history, tracks_[t].age, o.vote));
      }
    round_dets_.clear();
    round_cuboids_.clear();
    round_det_classes_.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (det_to_track_[i] < 0) {
        round_dets_.push_back(int(i));
        round_cuboids_.push_back(world_cuboids_[i]);
        round_det_classes_.push_back(obstacles[i].cls);
      }
    associate(round_predicted_, round_cuboids_, o.association, round_match_, association_,
              round_missed_, round_track_classes_, round_det_classes_, round_last_centres_);
    for (std::size_t r = 0; r < round_tracks_.size(); ++r)
      if (round_match_[r] >= 0) {
        track_to_det_[round_tracks_[r]] = round_dets_[round_match_[r]];
        det_to_track_[round_dets_[round_match_[r]]] = round_tracks_[r];
      }
  }

  // Merges: a reported track without a detection whose prediction lies in the footprint of the
  // detection another reported track (no duplicate of it) took. The detection is cut among them
  // (split); where it is not, both are held on their predictions.
  split_.assign(tracks_.size(), 0);
  if (o.split.enabled) {
    split_merges(obstacles);
    n = obstacles.size();
  }
  held_.assign(tracks_.size(), 0);
  if (o.merge_hold_frames > 0)
    for (std::size_t b = 0; b < tracks_.size(); ++b) {
      if (tracks_[b].held >= o.merge_hold_frames) continue;
      for (std::size_t a = 0; a < tracks_.size(); ++a)
        if (!split_[a] && tracks_[a].held < o.merge_hold_frames && merged_into(a, b)) {
          held_[a] = held_[b] = 1;
          break;
        }
    }

  // Update the associated tracks; age the others.
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    Track& tr = tracks_[t];
    ++tr.age;
    const int d = track_to_det_[t];
    // Frames on pieces count on through a hold; a whole detection or a miss ends the run.
    tr.split = split_[t] ? tr.split + 1 : (held_[t] ? tr.split : 0);
    if (held_[t]) {
      // Held through a merge: the prediction stands; the class of a detection it took counts.
      ++tr.held;
      tr.motion = MotionSource::kNone;
      if (d >= 0) {
        tr.state = TrackState::kConfirmed;
        push_capped(tr.class_history, obstacles[d].cls, o.history_length);
      } else {
        tr.state = TrackState::kCoasting;
      }
      continue;
    }
    tr.held = 0;
    if (d < 0) {
      ++tr.misses;
      tr.motion = MotionSource::kNone;
      if (tr.state != TrackState::kTentative) tr.state = TrackState::kCoasting;
      continue;
    }
    const Eigen::Vector2d centre = world_cuboids_[d].center.head<2>();
    const double since = (timestamp_ns - tr.last_hit_ns) * 1e-9;
    const auto cut = [&](const Obstacle& x) {
      return o.clipped.enabled && x.clipped &&
             (o.clipped.pedestrians || x.cls != ObjectClass::kPedestrian);
    };
    // An extended object: its motion may come from its near edges (EdgeMotionOptions).
    // The detection or the track's last one long enough; a pedestrian detection only with
    // edge.pedestrians.
    const auto long_enough = [&](const Obstacle& x) {
      return std::max(x.cuboid.size.x(), x.cuboid.size.y()) >= o.edge.min_length_m;
    };
    const bool extended =
        o.edge.enabled && (o.edge.pedestrians || obstacles[d].cls != ObjectClass::kPedestrian) &&
        (!o.edge.agv_only || obstacles[d].cls == ObjectClass::kAgv ||
         voted_class(tr.class_history, tr.age, o.vote) == ObjectClass::kAgv) &&
        (long_enough(obstacles[d]) || long_enough(tr.last));
    // The near-edge motion of an extended object since the last detection, when usable
    // (midpoint_fallback: see edge_motion); then fed to the filter as velocities.
    const auto edge_measurement = [&](bool midpoint_fallback) -> std::optional<EdgeMotion> {
      const EdgeMotion em =
          edge_motion(tr.contour, world_contours_[d], world_cuboids_[d].yaw,
                      world_from_vehicle_.translation().head<2>(), o.edge.margin_m,
                      midpoint_fallback);
      if (!edge_usable(em, since, o.max_speed_mps)) return std::nullopt;
      return em;
    };
    const auto take_edge_motion = [&](const EdgeMotion& em) {
      update_edge_velocity(tr.filter, em, since, o.edge.velocity_sigma_mps,
                           o.kalman.centroid_velocity_sigma_mps);
      tr.motion = MotionSource::kEdge;
      tr.has_velocity = true;
    };
    if (obstacles[d].split && extended && !o.split.long_piece_motion) {
      // A piece of a long object: its contour ends at the cut, which moves with the other
      // tracks' predictions, so neither its edges nor its centre measure the motion.
      tr.motion = MotionSource::kNone;
      tr.filter.update_position(centre, o.kalman);
    } else if (cut(obstacles[d]) || cut(tr.last)) {
      // A cut footprint on either side: no motion measurement (ClippedOptions), but the near
      // edges of an extended object's cut cluster, along the axes on which the cut is far.
      tr.motion = MotionSource::kNone;
      if (!cut(obstacles[d]))
        tr.filter.reset_position(centre, o.kalman.position_sigma_m);
      else if (o.clipped.position_sigma_m > 0)
        tr.filter.update_position(centre, o.clipped.position_sigma_m);
      if (o.edge.clipped && extended)
        if (const std::optional<EdgeMotion> em = edge_measurement(false)) take_edge_motion(*em);
    } else {
      // Motion since the track's last detection: ICP between the contours, else the centroids.
      const Eigen::Vector2d centroid_motion = centre - tr.last_centre;
      Eigen::Vector2d motion = centroid_motion;
      tr.motion = MotionSource::kCentroid;
      const Eigen::Vector2d predicted_motion = predicted_[t] - tr.last_centre;
      const IcpResult icp = icp_2d(tr.contour, world_contours_[d], o.icp, icp_,
                                   o.icp_from_prediction && tr.has_velocity ? &predicted_motion : nullptr);
      if (icp.converged) {
        const Eigen::Vector2d icp_motion = icp.rotation * tr.last_centre + icp.translation - tr.last_centre;
        if ((icp_motion - centroid_motion).norm() <= o.icp_max_disagreement_m) {
          motion = icp_motion;
          tr.motion = MotionSource::kIcp;
        }
      }
      if (tr.motion != MotionSource::kIcp && extended) {
        // ICP failed on an extended object: its near edges, the position moved to the centre
        // without touching the velocity (the centre moves with the visible extent).
        if (const std::optional<EdgeMotion> em = edge_measurement(true)) {
          tr.filter.reset_position(centre, o.kalman.position_sigma_m);
          take_edge_motion(*em);
        }
      }
      if (tr.motion == MotionSource::kEdge) {
        // Measured above.
      } else if (since > 0 && motion.norm() > o.max_speed_mps * since) {
        tr.motion = MotionSource::kNone;
        tr.filter.update_position(centre, o.kalman);
      } else if (since > 0 && tr.motion != MotionSource::kNone) {
        const double sigma = tr.motion == MotionSource::kIcp ? o.kalman.icp_velocity_sigma_mps
                                                             : o.kalman.centroid_velocity_sigma_mps;
        tr.filter.update(centre, motion / since, sigma, o.kalman);
        tr.has_velocity = true;
      } else {
        tr.filter.update_position(centre, o.kalman);
      }
    }
    ++tr.hits;
    tr.misses = 0;
    if (tr.state == TrackState::kCoasting) tr.state = TrackState::kConfirmed;
    tr.last_hit_ns = timestamp_ns;
    tr.last_centre = centre;
    tr.contour = world_contours_[d];
    tr.last_yaw = world_cuboids_[d].yaw;
    tr.last = obstacles[d];
    // A piece's class is the whole merged detection's, which says nothing of this object.
    if (!obstacles[d].split) push_capped(tr.class_history, obstacles[d].cls, o.history_length);
  }

  // New tentative tracks for the detections no track took.
  for (std::size_t i = 0; i < n; ++i) {
    if (det_to_track_[i] >= 0) continue;
    Track tr;
    tr.id = next_id_++;
    tr.age = 1;
    tr.hits = 1;
    tr.state = o.confirm_hits <= 1 ? TrackState::kConfirmed : TrackState::kTentative;
    tr.filter.init(world_cuboids_[i].center.head<2>(), o.kalman);
    tr.last_hit_ns = timestamp_ns;
    tr.last_centre = world_cuboids_[i].center.head<2>();
    tr.contour = world_contours_[i];
    tr.last_yaw = world_cuboids_[i].yaw;
    tr.last = obstacles[i];
    tr.class_history.reserve(std::min(o.history_length, 16));
    tr.class_history.push_back(obstacles[i].cls);
    det_to_track_[i] = int(tracks_.size());
    tracks_.push_back(std::move(tr));
  }

  // Confirmations (away from the reported tracks) and duplicates.
  for (Track& tr : tracks_)
    if (tr.state == TrackState::kTentative && tr.misses == 0 && tr.hits >= o.confirm_hits &&
        !near_reported(tr))
      tr.state = TrackState::kConfirmed;
  demote_duplicates();

  // Trails, then the output: the detections with their tracks' fields.
  for (Track& tr : tracks_) push_capped(tr.trail, TrailPoint{timestamp_ns, tr.filter.position()}, o.history_length);
  for (std::size_t i = 0; i < n; ++i) fill_output(tracks_[det_to_track_[i]], obstacles[i]);

  // Coasting tracks still reported, then the deletions.
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    const Track& tr = tracks_[t];
    const bool held = t < held_.size() && held_[t] && track_to_det_[t] < 0;
    if (!held && (tr.state != TrackState::kCoasting || tr.misses == 0 || tr.misses > o.report_coast_frames))
      continue;
    Obstacle c = tr.last;
    c.split = false;  // a prediction, not a piece of this frame's detection
    const Eigen::Vector2d shift = tr.filter.position() - tr.last_centre;
    c.cuboid.center.head<2>() = apply(vehicle_from_world_, tr.filter.position());
    c.cuboid.yaw = wrap_angle(tr.last_yaw - ego_yaw);
    for (std::size_t k = 0; k < c.polygon.size() && k < tr.contour.size(); ++k)
      c.polygon[k] = apply(vehicle_from_world_, tr.contour[k] + shift);
    fill_output(tr, c);
    obstacles.push_back(std::move(c));
  }
  std::erase_if(tracks_, [&](const Track& tr) {
    return tr.misses > (tr.state == TrackState::kTentative ? o.tentative_max_misses : o.max_misses);
  });
  return event;
}

void Tracker::to_world(const Obstacle& o, std::size_t i) {
  Cuboid c = o.cuboid;
  c.center.head<2>() = apply(world_from_vehicle_, o.cuboid.center.head<2>());
  c.yaw = wrap_angle(c.yaw + yaw_of(world_from_vehicle_));
  world_cuboids_[i] = c;
  auto& contour = world_contours_[i];
  contour.resize(o.polygon.size());
  for (std::size_t k = 0; k < contour.size(); ++k)
    contour[k] = apply(world_from_vehicle_, o.polygon[k]);
}

void Tracker::split_merges(std::vector<Obstacle>& obstacles) {
  const TrackerOptions& o = options_;
  const double ego_yaw = yaw_of(world_from_vehicle_);
  const std::size_t n = obstacles.size();
  const auto splittable = [&](const Track& t) {
    return t.state != TrackState::kTentative && t.split < o.split.max_frames;
  };
  for (std::size_t d = 0; d < n; ++d) {
    const int a = det_to_track_[d];
    if (a < 0 || !splittable(tracks_[a]) || obstacles[d].polygon.size() < 3) continue;
    // The group: a, and the tracks merged into its detection (merged_into) that are no
    // duplicates of another member either.
    seed_tracks_.assign(1, a);
    for (std::size_t b = 0; b < tracks_.size(); ++b) {
      if (split_[b] || !splittable(tracks_[b]) || !merged_into(std::size_t(a), b)) continue;
      bool duplicate = false;
      for (std::size_t s = 1; s < seed_tracks_.size(); ++s)
        duplicate = duplicate || duplicates(tracks_[seed_tracks_[s]], tracks_[b]);
      if (!duplicate) seed_tracks_.push_back(int(b));
    }
    if (seed_tracks_.size() < 2) continue;
    int others = 0;
    for (int t : seed_tracks_)
      others += voted_class(tracks_[t].class_history, tracks_[t].age, o.vote) !=
                ObjectClass::kPedestrian;
    if (others > o.split.max_other_tracks) continue;
    // Cut in the vehicle frame, the detection's own.
    seeds_.clear();
    for (int t : seed_tracks_) {
      const Track& tr = tracks_[t];
      seeds_.push_back({apply(vehicle_from_world_, predicted_[t]), tr.last.cuboid.size.head<2>(),
                        wrap_angle(tr.last_yaw - ego_yaw)});
    }
    split_footprint(obstacles[d].polygon, obstacles[d].polygon_visible, seeds_, pieces_);
    bool usable = true;
    for (const FootprintPiece& p : pieces_)
      usable = usable && p.area_m2 > 0 && p.area_m2 >= o.split.min_piece_area_m2;
    if (!usable) continue;
    const Obstacle whole = obstacles[d];
    for (std::size_t k = 0; k < seed_tracks_.size(); ++k) {
      const int t = seed_tracks_[k];
      const std::size_t i = k == 0 ? d : obstacles.size();
      if (k > 0) {
        obstacles.push_back(whole);
        world_cuboids_.emplace_back();
        if (world_contours_.size() < obstacles.size()) world_contours_.emplace_back();
        det_to_track_.push_back(t);
        track_to_det_[t] = int(i);
      }
      Obstacle& piece = obstacles[i];
      piece.polygon = pieces_[k].polygon;
      piece.polygon_visible = pieces_[k].visible;
      Eigen::Vector2d centre, size;
      piece_bounds(piece.polygon, whole.cuboid.yaw, centre, size);
      piece.cuboid.center.head<2>() = centre;
      piece.cuboid.size.head<2>() = size;
      piece.split = true;
      to_world(piece, i);
      split_[t] = 1;
    }
  }
}

bool Tracker::merged_into(std::size_t a, std::size_t b) const {
  const int d = track_to_det_[a];
  const Track& ta = tracks_[a];
  const Track& tb = tracks_[b];
  if (d < 0 || track_to_det_[b] >= 0 || ta.state == TrackState::kTentative ||
      tb.state == TrackState::kTentative || tb.misses > 0)
    return false;
  const Cuboid& c = world_cuboids_[std::size_t(d)];
  const double gate = options_.association.footprint_gate_m;
  // <= is false for a NaN prediction: no merge.
  return c.footprint_distance(predicted_[a]) <= gate &&
         c.footprint_distance(predicted_[b]) <= gate && !duplicates(ta, tb);
}

bool Tracker::duplicates(const Track& a, const Track& b) const {
  // Two tracks both measured on pieces: the cut gives each piece a share of the gap between them.
  const double d = a.split > 0 && b.split > 0
                       ? std::min(options_.split.duplicate_distance_m, options_.duplicate_distance_m)
                       : options_.duplicate_distance_m;
  if ((a.filter.position() - b.filter.position()).squaredNorm() >= d * d) return false;
  if (!a.has_velocity || !b.has_velocity) return true;
  const double dv = options_.duplicate_max_velocity_difference_mps;
  return (a.filter.velocity() - b.filter.velocity()).squaredNorm() <= dv * dv;
}

bool Tracker::near_reported(const Track& t) const {
  if (options_.duplicate_distance_m <= 0) return false;
  for (const Track& u : tracks_)
    if (&u != &t && u.state != TrackState::kTentative && duplicates(u, t)) return true;
  return false;
}

void Tracker::demote_duplicates() {
  const double d = options_.duplicate_distance_m;
  if (d <= 0) return;
  // The track with more hits (then the older, lower id) of each close pair stays reported.
  for (Track& a : tracks_) {
    if (a.state == TrackState::kTentative) continue;
    for (const Track& b : tracks_) {
      if (&a == &b || b.state == TrackState::kTentative) continue;
      const bool b_wins = b.hits > a.hits || (b.hits == a.hits && b.id < a.id);
      if (b_wins && duplicates(a, b)) {
        a.state = TrackState::kTentative;
        break;
      }
    }
  }
}

void Tracker::predicted_footprints(std::int64_t timestamp_ns, const Rigid3* pose,
                                   std::vector<TrackFootprint>& out) const {
  out.clear();
  const double dt = (timestamp_ns - last_ns_) * 1e-9;
  if (!started_ || (pose != nullptr) != had_pose_ || !(dt >= 0) || dt > options_.max_frame_gap_s)
    return;
  const Rigid3 world_from_vehicle = pose ? *pose : Rigid3::identity();
  const Rigid3 vehicle_from_world = world_from_vehicle.inverse();
  const double ego_yaw = yaw_of(world_from_vehicle);
  for (const Track& t : tracks_) {
    if (t.state == TrackState::kTentative || t.class_history.empty()) continue;
    Eigen::Vector2d world = t.filter.position();
    if (t.has_velocity) world += t.filter.velocity() * dt;
    TrackFootprint f;
    f.cuboid = t.last.cuboid;
    f.cuboid.center.head<2>() = apply(vehicle_from_world, world);
    f.cuboid.yaw = wrap_angle(t.last_yaw - ego_yaw);
    f.cls = voted_class(t.class_history, t.age + 1, options_.vote);
    out.push_back(f);
  }
}

void Tracker::fill_output(const Track& t, Obstacle& o) const {
  o.id = t.id;
  o.track_age = t.age;
  o.track_state = track_state_name(t.state);
  o.motion_source = motion_source_name(t.motion);
  if (t.has_velocity) {
    o.velocity = rotate(vehicle_from_world_, t.filter.velocity());
    o.speed = o.velocity.norm();
    o.heading = std::atan2(o.velocity.y(), o.velocity.x());
  } else {
    o.velocity.setConstant(kNaN);
    o.speed = o.heading = kNaN;
  }
}

}  // namespace omni
