#include "omni/eval/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>
#include <set>
#include <tuple>

#include "omni/core/assignment.hpp"

namespace omni {

using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double ratio(double num, double den) { return den > 0 ? num / den : kNaN; }
json ratio_json(double v) { return std::isnan(v) ? json(nullptr) : json(v); }

Eigen::Vector2d ground_xy(const Cuboid& c) { return c.center.head<2>(); }

// Nearest-rank percentile of unsorted values (NaN when empty).
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t k = std::size_t(std::ceil(q * double(v.size())));
  return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / double(v.size()));
}

// The running state of one row (all obstacles or pedestrians) of one source.
struct RowState {
  bool pedestrian_row = false;
  bool class_aware = false;  // pedestrian row only: pedestrian predictions against GT pedestrians
  // Pedestrian row of a pedestrian detector's source (EvalOptions::pedestrian_detector_sources):
  // every prediction is a pedestrian claim, whatever class a classifier gave it.
  bool all_pedestrian_claims = false;
  MotRow row;
  std::vector<std::pair<std::int64_t, std::int64_t>> previous;  // last frame's (GT id, pred id) TPs
  // For the ID switches: per GT id, the prediction id it was last matched to and that frame.
  std::map<std::int64_t, std::pair<std::int64_t, std::int64_t>> last_pred_of_gt;
  struct GtTrack {
    std::int64_t counted = 0, tracked = 0;
    bool was_tracked = false, ever_tracked = false;
  };
  std::map<std::int64_t, GtTrack> gt_tracks;
  std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t> id_overlap;  // (GT id, pred id) -> frames
  std::map<std::int64_t, std::int64_t> pred_detections;                     // pred id -> frames counted
};

void add_velocity(VelocityErrors& e, const Obstacle& p, const GtObject& g) {
  if (!p.velocity.allFinite()) {
    ++e.without_estimate;
    return;
  }
  e.speed_error_mps.push_back((p.velocity - g.velocity).norm());
  const double a = std::atan2(p.velocity.y(), p.velocity.x()) - std::atan2(g.velocity.y(), g.velocity.x());
  e.heading_error_deg.push_back(std::abs(std::remainder(a, 2 * std::numbers::pi)) * 180 / std::numbers::pi);
}

void add_static(StaticSpeeds& e, const Obstacle& p) {
  if (!p.velocity.allFinite()) ++e.without_estimate;
  else e.speed_mps.push_back(p.velocity.norm());
}

void step(RowState& s, std::int64_t frame, const std::vector<const Obstacle*>& all_preds,
          const std::vector<GtObject>& gt, const EvalOptions& o, const TrackingEvalOptions& t) {
  MotCounts& c = s.row.counts;
  // The row's predictions and GT candidates.
  std::vector<const Obstacle*> preds;
  for (const Obstacle* p : all_preds)
    if (!(s.pedestrian_row && s.class_aware) || s.all_pedestrian_claims ||
        p->cls == ObjectClass::kPedestrian)
      preds.push_back(p);
  std::vector<int> cand;  // GT indices that take part in the matching
  std::vector<bool> target(gt.size(), false);  // counted GT objects this row is after
  for (std::size_t g = 0; g < gt.size(); ++g) {
    const bool ped = gt[g].cls == ObjectClass::kPedestrian;
    if (s.pedestrian_row && s.class_aware && !ped) continue;
    cand.push_back(int(g));
    target[g] = counts_towards_recall(gt[g], o) && (!s.pedestrian_row || ped);
  }

  // Matching: last frame's true-positive pairs first when they may still match (CLEAR-MOT), then
  // the detection rule's greedy assignment by centre distance for the rest.
  std::vector<int> match(preds.size(), -1);
  std::vector<bool> taken(gt.size(), false);
  for (const auto& [gid, pid] : s.previous) {
    int pi = -1, gi = -1;
    for (std::size_t p = 0; p < preds.size() && pi < 0; ++p)
      if (preds[p]->id == pid && match[p] < 0) pi = int(p);
    for (int g : cand)
      if (gt[g].id == gid && !taken[g]) gi = g;
    if (pi >= 0 && gi >= 0 && can_match(*preds[pi], gt[gi], o)) {
      match[pi] = gi;
      taken[gi] = true;
    }
  }
  std::vector<std::tuple<double, int, int>> pairs;
  for (std::size_t p = 0; p < preds.size(); ++p) {
    if (match[p] >= 0) continue;
    for (int g : cand)
      if (!taken[g] && can_match(*preds[p], gt[g], o))
        pairs.emplace_back((ground_xy(preds[p]->cuboid) - ground_xy(gt[g].cuboid)).norm(), int(p), g);
  }
  std::sort(pairs.begin(), pairs.end());
  for (const auto& [d, p, g] : pairs) {
    if (match[p] >= 0 || taken[g]) continue;
    match[p] = g;
    taken[g] = true;
  }

  // Outcomes.
  s.previous.clear();
  std::vector<bool> tracked(gt.size(), false);
  std::vector<bool> counted_pred(preds.size(), false);  // a true or false positive (not ignored)
  for (std::size_t p = 0; p < preds.size(); ++p) {
    const int g = match[p];
    if (g >= 0 && target[g]) {
      ++c.tp;
      counted_pred[p] = true;
      tracked[g] = true;
      c.distance_sum_m += (ground_xy(preds[p]->cuboid) - ground_xy(gt[g].cuboid)).norm();
      const auto last = s.last_pred_of_gt.find(gt[g].id);
      if (last != s.last_pred_of_gt.end() && last->second.first != preds[p]->id) {
        ++c.id_switches;
        s.row.id_switches.push_back(
            {frame, last->second.second, gt[g].id, last->second.first, preds[p]->id});
      }
      s.last_pred_of_gt[gt[g].id] = {preds[p]->id, frame};
      s.previous.emplace_back(gt[g].id, preds[p]->id);
      const double speed = gt[g].velocity.norm();
      if (gt[g].cls == ObjectClass::kPedestrian && speed >= t.pedestrian_speed_mps[0] &&
          speed <= t.pedestrian_speed_mps[1])
        add_velocity(s.row.velocity["pedestrian"], *preds[p], gt[g]);
      if (!s.pedestrian_row && gt[g].cls == ObjectClass::kAgv && speed >= t.agv_min_speed_mps)
        add_velocity(s.row.velocity["agv"], *preds[p], gt[g]);
      if (!s.pedestrian_row && speed < t.static_max_speed_mps)
        add_static(s.row.static_speed[std::string(class_name(gt[g].cls))], *preds[p]);
    } else if (g >= 0 || unmatched_is_ignored(*preds[p], gt, o)) {
      ++c.ignored;
      if (!s.pedestrian_row && g < 0 && on_structure(*preds[p], gt))
        add_static(s.row.static_speed["structure"], *preds[p]);
    } else {
      ++c.fp;
      counted_pred[p] = true;
    }
  }
  for (int g : cand) {
    if (!target[g]) continue;
    ++c.gt;
    if (!tracked[g]) ++c.fn;
    RowState::GtTrack& tr = s.gt_tracks[gt[g].id];
    ++tr.counted;
    if (tracked[g]) {
      ++tr.tracked;
      if (tr.ever_tracked && !tr.was_tracked) ++c.fragmentations;  // tracked again after a gap
      tr.ever_tracked = true;
    }
    tr.was_tracked = tracked[g];
  }
  // IDF1: per (GT trajectory, predicted trajectory) the frames in which both are present and
  // within the match distance; the predictions counted are the true and false positives.
  for (std::size_t p = 0; p < preds.size(); ++p) {
    if (!counted_pred[p]) continue;
    ++s.pred_detections[preds[p]->id];
    for (int g : cand)
      if (target[g] && can_match(*preds[p], gt[g], o)) ++s.id_overlap[{gt[g].id, preds[p]->id}];
  }
}

void finish(RowState& s, const TrackingEvalOptions& t) {
  MotCounts& c = s.row.counts;
  for (const auto& [id, tr] : s.gt_tracks) {
    if (tr.counted == 0) continue;
    ++c.gt_tracks;
    const double share = double(tr.tracked) / double(tr.counted);
    if (share >= t.mostly_tracked) ++c.mostly_tracked;
    else if (share <= t.mostly_lost) ++c.mostly_lost;
    else ++c.partially_tracked;
  }
  // The one-to-one assignment of GT to predicted trajectories with the most overlapping frames
  // (Hungarian on the negated overlaps; pairs that never overlap may not be assigned).
  std::map<std::int64_t, int> gt_index, pred_index;
  for (const auto& [key, n] : s.id_overlap) {
    gt_index.try_emplace(key.first, int(gt_index.size()));
    pred_index.try_emplace(key.second, int(pred_index.size()));
  }
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(gt_index.size(), pred_index.size(), kForbiddenCost);
  for (const auto& [key, n] : s.id_overlap) cost(gt_index[key.first], pred_index[key.second]) = -double(n);
  const std::vector<int> assigned = hungarian_assign(cost);
  c.idtp = 0;
  for (std::size_t r = 0; r < assigned.size(); ++r)
    if (assigned[r] >= 0) c.idtp += std::int64_t(-cost(r, assigned[r]));
  std::int64_t pred_total = 0;
  for (const auto& [id, n] : s.pred_detections) pred_total += n;
  c.idfn = c.gt - c.idtp;
  c.idfp = pred_total - c.idtp;
}

json velocity_json(const VelocityErrors& e) {
  return {{"pairs", e.speed_error_mps.size()},
          {"without_estimate", e.without_estimate},
          {"rmse_mps", ratio_json(e.rmse_mps())},
          {"p95_mps", ratio_json(e.p95_mps())},
          {"heading_rmse_deg", ratio_json(e.heading_rmse_deg())},
          {"heading_p95_deg", ratio_json(e.heading_p95_deg())}};
}

json row_json(const MotRow& r) {
  const MotCounts& c = r.counts;
  json v = json::object();
  for (const auto& [name, e] : r.velocity) v[name] = velocity_json(e);
  json st = json::object();
  for (const auto& [name, e] : r.static_speed)
    st[name] = {{"pairs", e.speed_mps.size()},
                {"without_estimate", e.without_estimate},
                {"rms_mps", ratio_json(e.rms_mps())},
                {"p95_mps", ratio_json(e.p95_mps())}};
  json sw = json::array();
  for (const IdSwitch& e : r.id_switches)
    sw.push_back({{"frame", e.frame}, {"last_frame", e.last_frame}, {"gt_id", e.gt_id},
                  {"from", e.from}, {"to", e.to}});
  return {{"mota", ratio_json(c.mota())},
          {"motp_m", ratio_json(c.motp_m())},
          {"idf1", ratio_json(c.idf1())},
          {"idp", ratio_json(c.idp())},
          {"idr", ratio_json(c.idr())},
          {"gt", c.gt}, {"tp", c.tp}, {"fp", c.fp}, {"fn", c.fn}, {"ignored", c.ignored},
          {"id_switches", c.id_switches},
          {"id_switch_events", std::move(sw)},
          {"fragmentations", c.fragmentations},
          {"gt_tracks", c.gt_tracks},
          {"mostly_tracked", c.mostly_tracked},
          {"partially_tracked", c.partially_tracked},
          {"mostly_lost", c.mostly_lost},
          {"idtp", c.idtp}, {"idfp", c.idfp}, {"idfn", c.idfn},
          {"velocity", std::move(v)},
          {"static_speed", std::move(st)}};
}

std::string pct(double v) { return std::isnan(v) ? "n/a" : fmt::format("{:.1f}", 100 * v); }
std::string num(double v, int digits) { return std::isnan(v) ? "n/a" : fmt::format("{:.{}f}", v, digits); }

std::string display_name(const std::string& source) {
  if (source == "fused") return "Final list (tracked)";
  if (source == "dem") return "DEM";
  if (source == "window") return "Sliding Window";
  return source;
}

}  // namespace

void TrackingEvalOptions::check() const {
  for (const std::string& s : track_states)
    require(s == "tentative" || s == "confirmed" || s == "coasting", "track_states",
            "tentative, confirmed or coasting");
  require(mostly_tracked > 0 && mostly_tracked <= 1, "mostly_tracked", "a share in (0, 1]");
  require(mostly_lost >= 0 && mostly_lost < mostly_tracked, "mostly_lost", "a share in [0, mostly_tracked)");
  require(pedestrian_speed_mps[0] >= 0 && pedestrian_speed_mps[0] <= pedestrian_speed_mps[1],
          "pedestrian_speed_mps", "[min, max] with 0 <= min <= max (m/s)");
  require(agv_min_speed_mps >= 0, "agv_min_speed_mps", "a speed >= 0 (m/s)");
  require(static_max_speed_mps > 0, "static_max_speed_mps", "a positive speed (m/s)");
}

double StaticSpeeds::rms_mps() const { return rms(speed_mps); }
double StaticSpeeds::p95_mps() const { return percentile(speed_mps, 0.95); }
double VelocityErrors::rmse_mps() const { return rms(speed_error_mps); }
double VelocityErrors::p95_mps() const { return percentile(speed_error_mps, 0.95); }
double VelocityErrors::heading_rmse_deg() const { return rms(heading_error_deg); }
double VelocityErrors::heading_p95_deg() const { return percentile(heading_error_deg, 0.95); }

double MotCounts::mota() const { return gt > 0 ? 1.0 - double(fn + fp + id_switches) / double(gt) : kNaN; }
double MotCounts::motp_m() const { return ratio(distance_sum_m, double(tp)); }
double MotCounts::idf1() const { return ratio(2.0 * idtp, 2.0 * idtp + idfp + idfn); }
double MotCounts::idp() const { return ratio(double(idtp), double(idtp + idfp)); }
double MotCounts::idr() const { return ratio(double(idtp), double(idtp + idfn)); }

TrackingReport evaluate_tracking(const std::vector<GtFrame>& gt, const std::vector<ResultFrame>& pred,
                                 const EvalOptions& o, const TrackingEvalOptions& t) {
  TrackingEvalOptions checked = t;
  check_options(checked);
  TrackingReport report;
  report.track_states = t.track_states;
  report.static_max_speed_mps = t.static_max_speed_mps;
  std::map<std::int64_t, const GtFrame*> gt_by_frame;
  for (const GtFrame& f : gt) gt_by_frame[f.frame] = &f;
  std::map<std::int64_t, const ResultFrame*> frames;  // frame order
  for (const ResultFrame& f : pred)
    if (gt_by_frame.count(f.frame)) frames[f.frame] = &f;
  report.frames = std::int64_t(frames.size());

  // The sources and whether each classifies pedestrians at all.
  std::map<std::string, bool> labels_pedestrians{{"fused", false}};
  for (const auto& [i, f] : frames) {
    for (const Obstacle& p : f->obstacles)
      if (p.cls == ObjectClass::kPedestrian) labels_pedestrians["fused"] = true;
    for (const auto& [name, list] : f->hypotheses) {
      bool& l = labels_pedestrians[name];
      for (const Obstacle& p : list) l = l || p.cls == ObjectClass::kPedestrian;
    }
  }
  const std::set<std::string> states(t.track_states.begin(), t.track_states.end());
  for (const auto& [name, labels] : labels_pedestrians) {
    const bool agnostic = std::find(o.class_agnostic_sources.begin(), o.class_agnostic_sources.end(),
                                    name) != o.class_agnostic_sources.end();
    RowState all, ped;
    ped.pedestrian_row = true;
    const bool detector =
        std::find(o.pedestrian_detector_sources.begin(), o.pedestrian_detector_sources.end(),
                  name) != o.pedestrian_detector_sources.end();
    ped.class_aware = !agnostic && (labels || detector);
    ped.all_pedestrian_claims = ped.class_aware && detector;
    TrackingSourceResult& res = report.sources[name];
    res.class_aware = ped.class_aware;
    std::vector<const Obstacle*> preds;
    for (const auto& [i, f] : frames) {
      const std::vector<Obstacle>* list = &f->obstacles;
      if (name != "fused") {
        const auto h = f->hypotheses.find(name);
        if (h == f->hypotheses.end()) list = nullptr;
        else list = &h->second;
      }
      preds.clear();
      if (list) {
        ++res.frames;
        for (const Obstacle& p : *list)
          if (p.track_state.empty() || states.count(p.track_state)) preds.push_back(&p);
      }
      const std::vector<GtObject>& objects = gt_by_frame.at(i)->objects;
      step(all, i, preds, objects, o, t);
      step(ped, i, preds, objects, o, t);
    }
    finish(all, t);
    finish(ped, t);
    res.all = std::move(all.row);
    res.pedestrian = std::move(ped.row);
  }
  return report;
}

json to_json(const TrackingReport& r) {
  json sources = json::object();
  for (const auto& [name, s] : r.sources)
    sources[name] = {{"class_aware", s.class_aware},
                     {"frames", s.frames},
                     {"all", row_json(s.all)},
                     {"pedestrian", row_json(s.pedestrian)}};
  return {{"frames", r.frames},
          {"track_states", r.track_states},
          {"static_max_speed_mps", r.static_max_speed_mps},
          {"sources", std::move(sources)}};
}

std::string format_tracking(const TrackingReport& r) {
  std::string out;
  std::string states;
  for (const std::string& s : r.track_states) states += (states.empty() ? "" : ", ") + s;
  out += fmt::format("\nTracking (CLEAR-MOT, IDF1; tracks counted in the states: {})\n", states);
  out += fmt::format("{:<24} | {:<10} | {:>6} {:>6} {:>6} {:>6} {:>6} | {:>5} {:>5} | {:>4} {:>4} {:>4} {:>4} | {:>6} {:>6} {:>6}\n",
                     "APPROACH", "ROW", "MOTA", "MOTP m", "IDF1", "IDP", "IDR", "IDSW", "FRAG",
                     "GT", "MT", "PT", "ML", "FP", "FN", "TP");
  out += std::string(24, '-') + "-+-" + std::string(10, '-') + "-+-" + std::string(34, '-') + "+-" +
         std::string(12, '-') + "+-" + std::string(20, '-') + "+-" + std::string(20, '-') + "\n";
  for (const auto& [name, s] : r.sources) {
    for (const auto& [row, m] : {std::pair{"all", &s.all}, std::pair{"pedestrian", &s.pedestrian}}) {
      const MotCounts& c = m->counts;
      out += fmt::format("{:<24} | {:<10} | {:>6} {:>6} {:>6} {:>6} {:>6} | {:>5} {:>5} | {:>4} {:>4} {:>4} {:>4} | {:>6} {:>6} {:>6}\n",
                         display_name(name), row, pct(c.mota()), num(c.motp_m(), 3), pct(c.idf1()),
                         pct(c.idp()), pct(c.idr()), c.id_switches, c.fragmentations, c.gt_tracks,
                         c.mostly_tracked, c.partially_tracked, c.mostly_lost, c.fp, c.fn, c.tp);
    }
    if (!s.class_aware)
      out += fmt::format("{:<24} | (pedestrian row: class-agnostic rule, a track on another object is ignored)\n", "");
  }
  out += "\nVelocity error against the GT (moving objects: pedestrians walking, AGVs)\n";
  out += fmt::format("{:<24} | {:<10} | {:<10} | {:>6} {:>6} | {:>8} {:>8} | {:>9} {:>9}\n", "APPROACH", "ROW",
                     "GT CLASS", "PAIRS", "NO EST", "RMSE m/s", "p95 m/s", "HEAD RMSE", "HEAD p95");
  for (const auto& [name, s] : r.sources)
    for (const auto& [row, m] : {std::pair{"all", &s.all}, std::pair{"pedestrian", &s.pedestrian}})
      for (const auto& [cls, e] : m->velocity)
        out += fmt::format("{:<24} | {:<10} | {:<10} | {:>6} {:>6} | {:>8} {:>8} | {:>9} {:>9}\n",
                           display_name(name), row, cls, e.speed_error_mps.size(), e.without_estimate,
                           num(e.rmse_mps(), 3), num(e.p95_mps(), 3), num(e.heading_rmse_deg(), 1),
                           num(e.heading_p95_deg(), 1));
  out += fmt::format(
      "\nSpeed of standing objects (GT slower than {} m/s; structure: the predictions on it that "
      "match nothing)\n",
      r.static_max_speed_mps);
  out += fmt::format("{:<24} | {:<14} | {:>6} {:>6} | {:>8} {:>8}\n", "APPROACH", "GT CLASS",
                     "PAIRS", "NO EST", "RMS m/s", "p95 m/s");
  for (const auto& [name, s] : r.sources)
    for (const auto& [cls, e] : s.all.static_speed)
      out += fmt::format("{:<24} | {:<14} | {:>6} {:>6} | {:>8} {:>8}\n", display_name(name), cls,
                         e.speed_mps.size(), e.without_estimate, num(e.rms_mps(), 3),
                         num(e.p95_mps(), 3));
  return out;
}

}  // namespace omni
