#include "omni/eval/detection.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <tuple>

#include "omni/core/error.hpp"

namespace omni {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector2d ground_xy(const Cuboid& c) { return c.center.head<2>(); }

}  // namespace

bool on_structure(const Obstacle& p, const std::vector<GtObject>& gt) {
  const Eigen::Vector2d xy = ground_xy(p.cuboid);
  for (const GtObject& g : gt)
    if (g.cls == ObjectClass::kStructure && g.cuboid.footprint_contains(xy)) return true;
  return false;
}

namespace {

// Index of the distance bin of a GT object, or -1 beyond the last edge.
int distance_bin(const GtObject& g, const std::vector<double>& edges) {
  const double d = ground_xy(g.cuboid).norm();
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    const bool last = i + 2 == edges.size();
    if (d >= edges[i] && (d < edges[i + 1] || (last && d <= edges[i + 1]))) return int(i);
  }
  return -1;
}

// The outcome of one prediction: a match to a counted GT object is a true positive; a match to a
// GT object that does not count, or an unmatched one on structure or outside the area of interest,
// is ignored; else false.
Outcome outcome_of(int g, const std::vector<bool>& counted, const Obstacle& p,
                   const std::vector<GtObject>& gt, const EvalOptions& o) {
  if (g >= 0 && counted[g]) return Outcome::kTruePositive;
  if (g >= 0 || unmatched_is_ignored(p, gt, o)) return Outcome::kIgnored;
  return Outcome::kFalsePositive;
}

void add_outcome(RowResult& row, Outcome out, const Obstacle& p, const std::vector<GtObject>& gt,
                 const EvalOptions& o) {
  Counts& c = row.counts;
  if (out == Outcome::kTruePositive) ++c.tp;
  if (out == Outcome::kIgnored) ++c.ignored;
  if (out == Outcome::kFalsePositive) {
    ++c.fp;
    ++row.fp_near[nearest_gt_class(p, gt, o)];
  }
}

// Recall bookkeeping of the counted GT objects of one row (want: the classes the row looks for).
void add_gt(RowResult& row, const std::vector<GtObject>& gt, const std::vector<bool>& counted,
            const std::vector<bool>& found, const std::vector<bool>& wanted,
            const std::vector<double>& edges) {
  row.by_distance.assign(edges.size() > 1 ? edges.size() - 1 : 0, Counts{});
  for (std::size_t g = 0; g < gt.size(); ++g) {
    if (!counted[g] || !wanted[g]) continue;
    const int bin = distance_bin(gt[g], edges);
    Counts& cls = row.by_class[std::string(class_name(gt[g].cls))];
    if (found[g]) {
      ++cls.tp;
      if (bin >= 0) ++row.by_distance[bin].tp;
    } else {
      ++cls.fn;
      ++row.counts.fn;
      if (bin >= 0) ++row.by_distance[bin].fn;
    }
  }
}

double ratio(std::int64_t num, std::int64_t den) {
  return den > 0 ? double(num) / double(den) : kNaN;
}

// An undefined ratio is null in the report, in memory as in the file (JSON has no NaN).
json ratio_json(double v) { return std::isnan(v) ? json(nullptr) : json(v); }

json counts_json(const RowResult& r, const std::vector<double>& edges) {
  json bins = json::array();
  for (std::size_t i = 0; i < r.by_distance.size(); ++i)
    bins.push_back({{"min_m", edges[i]},
                    {"max_m", edges[i + 1]},
                    {"recall", ratio_json(r.by_distance[i].recall())},
                    {"tp", r.by_distance[i].tp},
                    {"fn", r.by_distance[i].fn}});
  json classes = json::object();
  for (const auto& [name, c] : r.by_class)
    classes[name] = {{"recall", ratio_json(c.recall())}, {"tp", c.tp}, {"fn", c.fn}};
  return {{"recall", ratio_json(r.counts.recall())},
          {"precision", ratio_json(r.counts.precision())},
          {"tp", r.counts.tp},
          {"fp", r.counts.fp},
          {"fn", r.counts.fn},
          {"ignored", r.counts.ignored},
          {"by_distance", std::move(bins)},
          {"by_class", std::move(classes)},
          {"fp_near", r.fp_near}};
}

void add_row(RowResult& into, const RowResult& r) {
  into.counts += r.counts;
  if (into.by_distance.size() < r.by_distance.size()) into.by_distance.resize(r.by_distance.size());
  for (std::size_t i = 0; i < r.by_distance.size(); ++i) into.by_distance[i] += r.by_distance[i];
  for (const auto& [name, c] : r.by_class) into.by_class[name] += c;
  for (const auto& [name, n] : r.fp_near) into.fp_near[name] += n;
}

std::string percent(double v) { return std::isnan(v) ? "n/a" : fmt::format("{:.1f} %", 100 * v); }

std::string join_frames(const std::vector<std::int64_t>& frames) {
  std::string s;
  for (std::size_t i = 0; i < frames.size() && i < 10; ++i)
    s += (i ? ", " : "") + std::to_string(frames[i]);
  if (frames.size() > 10) s += fmt::format(", ... ({} in all)", frames.size());
  return s;
}

json row_details(const std::vector<Obstacle>& preds, const std::vector<GtObject>& gt,
                 const std::vector<int>& match, const std::vector<Outcome>& outcome,
                 const std::vector<bool>& counted, const std::vector<bool>& wanted,
                 const EvalOptions& o) {
  json tp = json::array(), fp = json::array(), ignored = json::array(), fn = json::array();
  std::vector<bool> found(gt.size(), false);
  for (std::size_t p = 0; p < preds.size(); ++p) {
    const Eigen::Vector2d xy = ground_xy(preds[p].cuboid);
    const int g = match[p];
    if (outcome[p] == Outcome::kTruePositive) {
      found[g] = true;
      tp.push_back({{"index", p},
                    {"id", preds[p].id},
                    {"gt_id", gt[g].id},
                    {"distance_m", (xy - ground_xy(gt[g].cuboid)).norm()}});
    } else if (outcome[p] == Outcome::kFalsePositive) {
      fp.push_back({{"index", p},
                    {"id", preds[p].id},
                    {"xy", {xy.x(), xy.y()}},
                    {"near", nearest_gt_class(preds[p], gt, o)}});
    } else if (outcome[p] == Outcome::kIgnored) {
      ignored.push_back(p);
    }
  }
  for (std::size_t g = 0; g < gt.size(); ++g)
    if (counted[g] && wanted[g] && !found[g])
      fn.push_back({{"gt_id", gt[g].id},
                    {"class", std::string(class_name(gt[g].cls))},
                    {"xy", {gt[g].cuboid.center.x(), gt[g].cuboid.center.y()}}});
  return {{"tp", std::move(tp)},
          {"fp", std::move(fp)},
          {"ignored", std::move(ignored)},
          {"fn", std::move(fn)}};
}

json frame_details(const std::vector<Obstacle>& preds, const std::vector<GtObject>& gt,
                   const FrameSourceResult& r, const EvalOptions& o) {
  std::vector<bool> counted(gt.size()), is_ped(gt.size()), any(gt.size(), true);
  for (std::size_t g = 0; g < gt.size(); ++g) {
    counted[g] = counts_towards_recall(gt[g], o);
    is_ped[g] = gt[g].cls == ObjectClass::kPedestrian;
  }
  return {{"all", row_details(preds, gt, r.match, r.all_outcome, counted, any, o)},
          {"pedestrian",
           row_details(preds, gt, r.pedestrian_match, r.pedestrian_outcome, counted, is_ped, o)}};
}

// Whether a classifier relabelled a pedestrian detector's hypothesis: a class other than
// pedestrian, or a score of another class (the obstacle classifier writes pedestrian and agv).
bool was_classified(const Obstacle& p) {
  if (p.cls != ObjectClass::kPedestrian) return true;
  for (const auto& entry : p.scores)
    if (entry.first != "pedestrian") return true;
  return false;
}

// A pedestrian detector's hypotheses as what the detector claims: every one a pedestrian.
void as_proposals(const std::vector<Obstacle>& in, std::vector<Obstacle>& out) {
  if (&in != &out) out = in;
  for (Obstacle& p : out) p.cls = ObjectClass::kPedestrian;
}

}  // namespace

void EvalOptions::check() const {
  require(aoi_radius_x_m > 0 && aoi_radius_x_m <= 100, "aoi_radius_x_m", "a radius in (0, 100] m");
  require(aoi_radius_y_m > 0 && aoi_radius_y_m <= 100, "aoi_radius_y_m", "a radius in (0, 100] m");
  require(std::isfinite(aoi_center_x_m), "aoi_center_x_m", "a finite number");
  require(std::isfinite(aoi_center_y_m), "aoi_center_y_m", "a finite number");
  require(min_visible >= 0 && min_visible <= 1, "min_visible", "a fraction in [0, 1]");
  require(pedestrian_match_m > 0, "pedestrian_match_m", "a positive distance");
  require(object_match_m > 0, "object_match_m", "a positive distance");
  require(distance_bins_m.size() >= 2, "distance_bins_m", "at least 2 bin edges");
  for (std::size_t i = 1; i < distance_bins_m.size(); ++i)
    require(distance_bins_m[i] > distance_bins_m[i - 1], "distance_bins_m",
            "strictly increasing bin edges");
  require(distance_bins_m.front() >= 0, "distance_bins_m", "non-negative bin edges");
  require(fp_near_m >= 0 && std::isfinite(fp_near_m), "fp_near_m", "a distance >= 0 m");
  require(curve_step > 0 && std::isfinite(curve_step), "curve_step", "a model score step > 0");
  for (const std::string& name : pedestrian_detector_sources)
    require(!name.empty() && name != "fused", "pedestrian_detector_sources",
            "hypotheses source names (not fused)");
}

bool inside_area_of_interest(const Eigen::Vector2d& xy, const EvalOptions& o) {
  const double dx = (xy.x() - o.aoi_center_x_m) / o.aoi_radius_x_m;
  const double dy = (xy.y() - o.aoi_center_y_m) / o.aoi_radius_y_m;
  return dx * dx + dy * dy <= 1.0;
}

bool unmatched_is_ignored(const Obstacle& p, const std::vector<GtObject>& gt, const EvalOptions& o) {
  if (on_structure(p, gt)) return true;
  return o.ignore_outside_predictions && !inside_area_of_interest(ground_xy(p.cuboid), o);
}

bool counts_towards_recall(const GtObject& g, const EvalOptions& o) {
  return g.cls != ObjectClass::kStructure && inside_area_of_interest(ground_xy(g.cuboid), o) &&
         std::max(g.visible_left, g.visible_right) >= o.min_visible;
}

std::string nearest_gt_class(const Obstacle& p, const std::vector<GtObject>& gt,
                             const EvalOptions& o) {
  const Eigen::Vector2d xy = ground_xy(p.cuboid);
  const GtObject* nearest = nullptr;
  double best = o.fp_near_m;
  for (const GtObject& g : gt) {
    const double d = g.cuboid.footprint_distance(xy);
    if (d < best || (!nearest && d == best)) {  // ties: the first in the list
      best = d;
      nearest = &g;
    }
  }
  return nearest ? std::string(class_name(nearest->cls)) : "none";
}

bool can_match(const Obstacle& p, const GtObject& g, const EvalOptions& o) {
  const double d = (ground_xy(p.cuboid) - ground_xy(g.cuboid)).norm();
  if (g.cls == ObjectClass::kPedestrian) return d <= o.pedestrian_match_m;
  return d <= o.object_match_m || p.cuboid.footprint_contains(ground_xy(g.cuboid));
}

std::vector<int> greedy_match(const std::vector<Obstacle>& preds, const std::vector<GtObject>& gt,
                              const EvalOptions& o) {
  std::vector<std::tuple<double, int, int>> pairs;  // distance, prediction, GT
  for (std::size_t p = 0; p < preds.size(); ++p)
    for (std::size_t g = 0; g < gt.size(); ++g)
      if (can_match(preds[p], gt[g], o))
        pairs.emplace_back((ground_xy(preds[p].cuboid) - ground_xy(gt[g].cuboid)).norm(), int(p),
                           int(g));
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> match(preds.size(), -1);
  std::vector<bool> taken(gt.size(), false);
  for (const auto& [d, p, g] : pairs) {
    if (match[p] >= 0 || taken[g]) continue;
    match[p] = g;
    taken[g] = true;
  }
  return match;
}

double Counts::recall() const { return ratio(tp, tp + fn); }
double Counts::precision() const { return ratio(tp, tp + fp); }
Counts& Counts::operator+=(const Counts& c) {
  tp += c.tp;
  fp += c.fp;
  fn += c.fn;
  ignored += c.ignored;
  return *this;
}

FrameSourceResult evaluate_frame(const std::vector<Obstacle>& preds,
                                 const std::vector<GtObject>& gt, const EvalOptions& o,
                                 bool class_aware) {
  FrameSourceResult r;
  std::vector<bool> counted(gt.size()), is_ped(gt.size()), any(gt.size(), true);
  for (std::size_t g = 0; g < gt.size(); ++g) {
    counted[g] = counts_towards_recall(gt[g], o);
    is_ped[g] = gt[g].cls == ObjectClass::kPedestrian;
  }

  // All obstacles: every prediction against every GT object (structure and hidden ones included,
  // so that detecting them is neither rewarded nor punished).
  r.match = greedy_match(preds, gt, o);
  std::vector<bool> found(gt.size(), false);
  for (std::size_t p = 0; p < preds.size(); ++p) {
    r.all_outcome.push_back(outcome_of(r.match[p], counted, preds[p], gt, o));
    add_outcome(r.all, r.all_outcome.back(), preds[p], gt, o);
    if (r.match[p] >= 0) found[r.match[p]] = true;
  }
  add_gt(r.all, gt, counted, found, any, o.distance_bins_m);

  // Pedestrians.
  r.pedestrian_outcome.assign(preds.size(), Outcome::kNotCounted);
  r.pedestrian_match.assign(preds.size(), -1);
  std::vector<bool> ped_found(gt.size(), false);
  if (class_aware) {
    // Only pedestrian predictions count, matched against GT pedestrians only: one on any other
    // object is a misclassification, a false positive.
    std::vector<Obstacle> pp;
    std::vector<int> pp_index;
    std::vector<GtObject> gp;
    std::vector<int> gp_index;
    for (std::size_t p = 0; p < preds.size(); ++p)
      if (preds[p].cls == ObjectClass::kPedestrian) {
        pp.push_back(preds[p]);
        pp_index.push_back(int(p));
      }
    for (std::size_t g = 0; g < gt.size(); ++g)
      if (is_ped[g]) {
        gp.push_back(gt[g]);
        gp_index.push_back(int(g));
      }
    const std::vector<int> m = greedy_match(pp, gp, o);
    for (std::size_t i = 0; i < pp.size(); ++i) {
      const int g = m[i] >= 0 ? gp_index[m[i]] : -1;
      const Outcome out = outcome_of(g, counted, pp[i], gt, o);
      r.pedestrian_outcome[pp_index[i]] = out;
      r.pedestrian_match[pp_index[i]] = g;
      add_outcome(r.pedestrian, out, pp[i], gt, o);
      if (g >= 0) ped_found[g] = true;
    }
  } else {
    // A class-agnostic source claims no class: a hypothesis on another object is not false.
    for (std::size_t p = 0; p < preds.size(); ++p) {
      const int g = r.match[p];
      Outcome out;
      if (g >= 0 && is_ped[g] && counted[g])
        out = Outcome::kTruePositive;
      else if (g >= 0 || unmatched_is_ignored(preds[p], gt, o))
        out = Outcome::kIgnored;
      else
        out = Outcome::kFalsePositive;
      r.pedestrian_outcome[p] = out;
      r.pedestrian_match[p] = g;
      add_outcome(r.pedestrian, out, preds[p], gt, o);
      if (g >= 0) ped_found[g] = true;
    }
  }
  add_gt(r.pedestrian, gt, counted, ped_found, is_ped, o.distance_bins_m);
  return r;
}

double DemCellCounts::accuracy() const { return ratio(obstacle_tp + ground_tn, observed()); }
double DemCellCounts::obstacle_recall() const {
  return ratio(obstacle_tp, obstacle_tp + obstacle_fn);
}
double DemCellCounts::obstacle_precision() const {
  return ratio(obstacle_tp, obstacle_tp + obstacle_fp);
}
double DemCellCounts::centre_accuracy() const {
  return ratio(centre_correct, observed() + mixed);
}
DemCellCounts& DemCellCounts::operator+=(const DemCellCounts& c) {
  frames += c.frames;
  mixed += c.mixed;
  centre_correct += c.centre_correct;
  obstacle_tp += c.obstacle_tp;
  obstacle_fp += c.obstacle_fp;
  obstacle_fn += c.obstacle_fn;
  ground_tn += c.ground_tn;
  unknown += c.unknown;
  return *this;
}

DemCellCounts evaluate_dem_cells(const DemCells& cells, const std::vector<GtObject>& gt,
                                 const EvalOptions& o) {
  OMNI_CHECK(cells.states.type() == CV_8UC1) << "DEM cell states must be CV_8U";
  const DemGrid grid = cells.grid();
  // Truth: which of 4 x 4 sample points of each cell a footprint covers, and whether it covers
  // the centre; each footprint is rasterised over its bounding box only, not the whole grid.
  constexpr int kSub = 4;
  constexpr std::uint16_t kAllSamples = 0xFFFF;
  cv::Mat coverage(grid.rows, grid.cols, CV_16U, cv::Scalar(0));
  cv::Mat centre(grid.rows, grid.cols, CV_8U, cv::Scalar(0));
  for (const GtObject& g : gt) {
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Eigen::Vector2d& c : g.cuboid.footprint()) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    const int ix0 = std::max(0, int(std::floor((lo.x() - grid.x_min) / grid.cell_m)));
    const int iy0 = std::max(0, int(std::floor((lo.y() - grid.y_min) / grid.cell_m)));
    const int ix1 = std::min(grid.cols - 1, int(std::floor((hi.x() - grid.x_min) / grid.cell_m)));
    const int iy1 = std::min(grid.rows - 1, int(std::floor((hi.y() - grid.y_min) / grid.cell_m)));
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix) {
        const Eigen::Vector2d c = grid.cell_center(ix, iy);
        if (g.cuboid.footprint_contains(c)) centre.at<std::uint8_t>(iy, ix) = 1;
        std::uint16_t& mask = coverage.at<std::uint16_t>(iy, ix);
        for (int k = 0; k < kSub * kSub; ++k) {
          const Eigen::Vector2d p =
              c + grid.cell_m * Eigen::Vector2d((k % kSub + 0.5) / kSub - 0.5,
                                                (k / kSub + 0.5) / kSub - 0.5);
          if (g.cuboid.footprint_contains(p)) mask |= std::uint16_t(1u << k);
        }
      }
  }
  DemCellCounts c;
  c.frames = 1;
  for (int iy = 0; iy < grid.rows; ++iy) {
    const std::uint8_t* s = cells.states.ptr<std::uint8_t>(iy);
    const std::uint16_t* cover = coverage.ptr<std::uint16_t>(iy);
    const std::uint8_t* ctr = centre.ptr<std::uint8_t>(iy);
    for (int ix = 0; ix < grid.cols; ++ix) {
      if (s[ix] == std::uint8_t(DemCellState::kOutside)) continue;
      if (!inside_area_of_interest(grid.cell_center(ix, iy), o)) continue;
      const bool obstacle = s[ix] == std::uint8_t(DemCellState::kObstacle);
      if (!obstacle && s[ix] != std::uint8_t(DemCellState::kGround)) {
        ++c.unknown;
        continue;
      }
      if (obstacle == (ctr[ix] != 0)) ++c.centre_correct;
      if (cover[ix] != 0 && cover[ix] != kAllSamples)
        ++c.mixed;
      else if (obstacle && cover[ix])
        ++c.obstacle_tp;
      else if (obstacle)
        ++c.obstacle_fp;
      else if (cover[ix])
        ++c.obstacle_fn;
      else
        ++c.ground_tn;
    }
  }
  return c;
}

EvalReport evaluate(const std::vector<GtFrame>& gt, const std::vector<ResultFrame>& pred,
                    const EvalOptions& o, const DemCellsLoader& dem, bool details) {
  EvalReport r;
  r.distance_bins_m = o.distance_bins_m;
  r.fp_near_m = o.fp_near_m;
  std::map<std::int64_t, const GtFrame*> gt_by_frame;
  for (const GtFrame& f : gt)
    if (!gt_by_frame.emplace(f.frame, &f).second)
      r.notes.push_back(
          fmt::format("ground truth frame {} appears twice; the first is used", f.frame));
  std::map<std::int64_t, const ResultFrame*> pred_by_frame;
  std::set<std::string> source_names;
  for (const ResultFrame& f : pred) {
    if (!pred_by_frame.emplace(f.frame, &f).second)
      r.notes.push_back(
          fmt::format("prediction frame {} appears twice; the first is used", f.frame));
    for (const auto& [name, list] : f.hypotheses) source_names.insert(name);
  }
  for (const auto& [frame, f] : gt_by_frame)
    if (!pred_by_frame.count(frame)) r.missing_in_pred.push_back(frame);
  for (const auto& [frame, f] : pred_by_frame)
    if (!gt_by_frame.count(frame)) r.missing_in_gt.push_back(frame);

  // Pedestrian detectors (the window detector) are scored alone, every hypothesis a pedestrian
  // proposal; one a classifier relabelled is scored again with the classifier's classes.
  const auto is_detector = [&](const std::string& name) {
    return std::find(o.pedestrian_detector_sources.begin(), o.pedestrian_detector_sources.end(),
                     name) != o.pedestrian_detector_sources.end();
  };
  std::map<std::string, std::string> classified_of;  // "<source>+classifier" -> source
  for (const auto& [frame, f] : pred_by_frame)
    for (const auto& [name, list] : f->hypotheses)
      if (is_detector(name))
        for (const Obstacle& p : list)
          if (was_classified(p)) classified_of.emplace(name + "+classifier", name);
  for (const auto& entry : classified_of) source_names.insert(entry.first);

  const auto class_aware = [&](const std::string& name) {
    return std::find(o.class_agnostic_sources.begin(), o.class_agnostic_sources.end(), name) ==
           o.class_agnostic_sources.end();
  };
  r.sources["fused"].class_aware = class_aware("fused");
  for (const std::string& name : source_names) r.sources[name].class_aware = class_aware(name);

  static const std::vector<Obstacle> kNone;
  std::vector<Obstacle> proposals;  // a detector's hypotheses, each as a pedestrian
  // The evaluated frames: GT objects and the results, for the curves.
  std::vector<std::pair<const std::vector<GtObject>*, const ResultFrame*>> evaluated;
  for (const auto& [frame, pf] : pred_by_frame) {
    const auto it = gt_by_frame.find(frame);
    if (it == gt_by_frame.end()) continue;
    const std::vector<GtObject>& objects = it->second->objects;
    evaluated.emplace_back(&objects, pf);
    ++r.frames;
    json frame_detail = {{"frame", frame}, {"sources", json::object()}};
    for (const GtObject& g : objects) {
      const bool counted = counts_towards_recall(g, o);
      r.gt_counted += counted;
      r.gt_pedestrians_counted += counted && g.cls == ObjectClass::kPedestrian;
      r.gt_not_counted += !counted;
    }
    for (auto& [name, src] : r.sources) {
      const std::vector<Obstacle>* preds = &kNone;
      if (name == "fused") {
        preds = &pf->obstacles;
        ++src.frames;
      } else {
        const auto base = classified_of.find(name);
        const std::string& key = base == classified_of.end() ? name : base->second;
        if (const auto h = pf->hypotheses.find(key); h != pf->hypotheses.end()) {
          preds = &h->second;
          ++src.frames;
          if (is_detector(name)) {
            as_proposals(*preds, proposals);
            preds = &proposals;
          }
        }
      }
      const FrameSourceResult fr = evaluate_frame(*preds, objects, o, src.class_aware);
      src.predictions += std::int64_t(preds->size());
      add_row(src.all, fr.all);
      add_row(src.pedestrian, fr.pedestrian);
      if (details) frame_detail["sources"][name] = frame_details(*preds, objects, fr, o);
    }
    if (details) r.details.push_back(std::move(frame_detail));
    if (dem) {
      if (const std::optional<DemCells> cells = dem(frame)) {
        if (!r.dem_cells) r.dem_cells = DemCellCounts{};
        *r.dem_cells += evaluate_dem_cells(*cells, objects, o);
      } else {
        r.dem_frames_missing.push_back(frame);
      }
    }
  }

  // The detectors' curves over their threshold: the pedestrian row of the hypotheses kept.
  for (const std::string& name : source_names) {
    if (!is_detector(name)) continue;
    std::vector<double> scores;
    for (const auto& [objects, pf] : evaluated)
      if (const auto h = pf->hypotheses.find(name); h != pf->hypotheses.end())
        for (const Obstacle& p : h->second)
          if (p.window) scores.push_back(p.window->score);
    std::vector<CurvePoint>& curve = r.curves[name];
    for (const double t : curve_thresholds(scores, o.curve_step)) {
      CurvePoint point{t, {}};
      for (const auto& [objects, pf] : evaluated) {
        proposals.clear();
        if (const auto h = pf->hypotheses.find(name); h != pf->hypotheses.end())
          for (const Obstacle& p : h->second)
            if (!p.window || p.window->score >= t) proposals.push_back(p);
        as_proposals(proposals, proposals);
        point.counts += evaluate_frame(proposals, *objects, o, true).pedestrian.counts;
      }
      curve.push_back(point);
    }
    if (curve.empty()) r.curves.erase(name);
  }
  return r;
}

std::vector<double> curve_thresholds(const std::vector<double>& scores, double step) {
  OMNI_CHECK(step > 0) << "curve step must be positive";
  std::vector<double> out;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double s : scores)
    if (std::isfinite(s)) {
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
  if (!(lo <= hi)) return out;
  if ((hi - lo) / step + 2 > kMaxCurvePoints) step = (hi - lo) / (kMaxCurvePoints - 2);
  const double first = std::floor(lo / step) * step;
  for (int k = 0; k < kMaxCurvePoints; ++k) {
    const double t = first + k * step;
    if (t > hi) break;
    out.push_back(t);
  }
  return out;
}

EvalInputs read_eval_inputs(const std::string& gt_path, const std::string& pred_path,
                            bool skip_bad_lines) {
  std::string gt_file = gt_path;
  if (fs::is_directory(gt_path)) gt_file = (fs::path(gt_path) / "gt" / "objects.jsonl").string();
  if (!fs::exists(gt_file))
    throw Error(gt_file, "", "a ground-truth objects.jsonl (a simulated sequence's gt/)",
                "no such file");
  if (!fs::exists(pred_path))
    throw Error(pred_path, "", "an obstacles.jsonl written by omnistereo run", "no such file");
  EvalInputs in;
  in.gt = read_gt_objects(gt_file);
  in.pred = read_obstacles(pred_path, skip_bad_lines ? &in.bad_lines : nullptr);
  const fs::path dem_dir = fs::path(pred_path).parent_path() / "dem";
  if (fs::is_directory(dem_dir)) {
    const DemGrid grid = read_dem_grid(dem_dir);
    in.dem = [dem_dir, grid](std::int64_t frame) { return read_dem_cells(dem_dir, grid, frame); };
  }
  return in;
}

EvalReport evaluate_inputs(const EvalInputs& in, const EvalOptions& o, bool details) {
  EvalReport r = evaluate(in.gt, in.pred, o, in.dem, details);
  for (const std::string& b : in.bad_lines) r.notes.push_back("skipped " + b);
  return r;
}

EvalReport evaluate_files(const std::string& gt_path, const std::string& pred_path,
                          const EvalOptions& o, bool skip_bad_lines, bool details) {
  return evaluate_inputs(read_eval_inputs(gt_path, pred_path, skip_bad_lines), o, details);
}

json to_json(const EvalReport& r) {
  json detection = json::object();
  for (const auto& [name, s] : r.sources)
    detection[name] = {{"class_aware", s.class_aware},
                       {"frames", s.frames},
                       {"predictions", s.predictions},
                       {"all", counts_json(s.all, r.distance_bins_m)},
                       {"pedestrian", counts_json(s.pedestrian, r.distance_bins_m)}};
  json dem = nullptr;
  if (r.dem_cells) {
    const DemCellCounts& c = *r.dem_cells;
    dem = {{"frames", c.frames},
           {"accuracy", ratio_json(c.accuracy())},
           {"obstacle_recall", ratio_json(c.obstacle_recall())},
           {"obstacle_precision", ratio_json(c.obstacle_precision())},
           {"observed", c.observed()},
           {"mixed", c.mixed},
           {"centre_rule_accuracy", ratio_json(c.centre_accuracy())},
           {"obstacle_tp", c.obstacle_tp},
           {"obstacle_fp", c.obstacle_fp},
           {"obstacle_fn", c.obstacle_fn},
           {"ground_tn", c.ground_tn},
           {"unknown", c.unknown},
           {"frames_without_cells", r.dem_frames_missing}};
  }
  json curves = json::object();
  for (const auto& [name, curve] : r.curves) {
    json points = json::array();
    for (const CurvePoint& c : curve)
      points.push_back({{"threshold", c.threshold},
                        {"recall", ratio_json(c.counts.recall())},
                        {"precision", ratio_json(c.counts.precision())},
                        {"tp", c.counts.tp},
                        {"fp", c.counts.fp},
                        {"fn", c.counts.fn},
                        {"ignored", c.counts.ignored}});
    curves[name] = std::move(points);
  }
  return {{"frames", r.frames},
          {"gt",
           {{"counted", r.gt_counted},
            {"pedestrians_counted", r.gt_pedestrians_counted},
            {"not_counted", r.gt_not_counted}}},
          {"detection", std::move(detection)},
          {"curves", std::move(curves)},
          {"dem_cells", std::move(dem)},
          {"missing_in_pred", r.missing_in_pred},
          {"missing_in_gt", r.missing_in_gt},
          {"distance_bins_m", r.distance_bins_m},
          {"fp_near_m", r.fp_near_m},
          {"notes", r.notes}};
}

namespace {

// The paper's rows (source, label), in Table II's order: the window detector alone, then (when a
// classifier relabelled its hypotheses) the window detections the classifier calls pedestrian.
const std::vector<std::pair<std::string, std::string>>& paper_rows() {
  static const std::vector<std::pair<std::string, std::string>> rows = {
      {"window", "Sliding Window"},
      {"window+classifier", "Sliding Window + classifier"},
      {"dem", "DEM"},
      {"fused", "DEM + Sliding Window"}};
  return rows;
}

std::string source_label(const std::string& name) {
  for (const auto& [source, label] : paper_rows())
    if (source == name) return label;
  return name;
}

}  // namespace

std::string format_curves(const EvalReport& r) {
  std::string out;
  for (const auto& [name, curve] : r.curves) {
    out += fmt::format(
        "\n{} alone over the detector threshold (pedestrians; the hypotheses whose window score "
        "is at least T)\n{:>8} | {:>9} | {:>9} | {:>7} {:>7} {:>7}\n",
        source_label(name), "T", "RECALL", "PRECISION", "TP", "FP", "FN");
    for (const CurvePoint& c : curve)
      out += fmt::format("{:>8.2f} | {:>9} | {:>9} | {:>7} {:>7} {:>7}\n", c.threshold,
                         percent(c.counts.recall()), percent(c.counts.precision()), c.counts.tp,
                         c.counts.fp, c.counts.fn);
  }
  return out;
}

std::string format_report(const EvalReport& r) {
  // The paper's rows first, then any other source the results carry.
  const std::vector<std::pair<std::string, std::string>>& known = paper_rows();
  std::vector<std::pair<std::string, std::string>> rows;
  for (const auto& k : known)
    if (k.first != "window+classifier" || r.sources.count(k.first)) rows.push_back(k);
  for (const auto& entry : r.sources) {
    const std::string& name = entry.first;  // not a structured binding: clang cannot capture one
    if (std::none_of(known.begin(), known.end(), [&](auto& k) { return k.first == name; }))
      rows.emplace_back(name, name);
  }

  std::string out = fmt::format(
      "Detection, {} frames: {} GT objects count towards recall ({} pedestrians), {} do not "
      "(structure, hidden, outside the area of interest)\n",
      r.frames, r.gt_counted, r.gt_pedestrians_counted, r.gt_not_counted);
  const auto table = [&](const char* title, bool pedestrian) {
    out += fmt::format("\n{}\n{:<27} | {:>9} | {:>9} | {:>7} {:>7} {:>7} {:>7}\n", title,
                       "APPROACH", "RECALL", "PRECISION", "TP", "FP", "FN", "IGNORED");
    out += std::string(27, '-') + "-+-" + std::string(9, '-') + "-+-" + std::string(9, '-') +
           "-+-" + std::string(31, '-') + "\n";
    for (const auto& [name, label] : rows) {
      const auto it = r.sources.find(name);
      if (it == r.sources.end()) {
        out += fmt::format("{:<27} | {:>9} | {:>9} |  (not in the results)\n", label, "-", "-");
        continue;
      }
      const Counts& c = pedestrian ? it->second.pedestrian.counts : it->second.all.counts;
      out += fmt::format("{:<27} | {:>9} | {:>9} | {:>7} {:>7} {:>7} {:>7}", label,
                         percent(c.recall()), percent(c.precision()), c.tp, c.fp, c.fn, c.ignored);
      // Until obstacles are classified, a class-aware source has no pedestrians to count: say
      // so rather than leave a bare 0 %.
      if (pedestrian && it->second.class_aware && c.tp + c.fp == 0)
        out += "  (no prediction of class pedestrian)";
      out += "\n";
    }
  };
  table("Pedestrians (the paper's Table II)", true);
  out +=
      "(paper, Costea et al. 2015: Sliding Window 78 % / 96 %, DEM 85 % / 97 %, "
      "DEM + Sliding Window 93 % / 94 %)\n";
  table("All obstacles", false);

  // What the false positives are: the class of the GT object each lies nearest, or none.
  std::set<std::string> near_names;
  for (const auto& [name, s] : r.sources)
    for (const RowResult* row : {&s.pedestrian, &s.all})
      for (const auto& [cls, n] : row->fp_near) near_names.insert(cls);
  if (!near_names.empty()) {
    near_names.erase("none");
    std::vector<std::string> columns(near_names.begin(), near_names.end());
    columns.push_back("none");
    out += fmt::format(
        "\nFalse positives by the GT object nearest them (a footprint within {:g} m of the "
        "prediction's centre; none: no object that near)\n{:<27} | {:<10} |",
        r.fp_near_m, "APPROACH", "ROW");
    for (const std::string& cls : columns) out += fmt::format(" {:>14}", cls);
    out += "\n";
    for (const auto& [name, label] : rows) {
      const auto it = r.sources.find(name);
      if (it == r.sources.end()) continue;
      for (const auto& [row_name, row] :
           {std::pair{"pedestrian", &it->second.pedestrian}, std::pair{"all", &it->second.all}}) {
        if (row->counts.fp == 0) continue;
        out += fmt::format("{:<27} | {:<10} |", label, row_name);
        for (const std::string& cls : columns) {
          const auto n = row->fp_near.find(cls);
          out += fmt::format(" {:>14}", n == row->fp_near.end() ? 0 : n->second);
        }
        out += "\n";
      }
    }
  }

  // Recall per GT class of the all-obstacles row: which kinds of object a detector misses.
  std::set<std::string> class_names;
  for (const auto& [name, s] : r.sources)
    for (const auto& [cls, c] : s.all.by_class) class_names.insert(cls);
  if (!class_names.empty()) {
    out += fmt::format("\nRecall by class\n{:<27} |", "APPROACH");
    for (const std::string& cls : class_names) out += fmt::format(" {:>14}", cls);
    out += "\n";
    for (const auto& [name, label] : rows) {
      const auto it = r.sources.find(name);
      if (it == r.sources.end()) continue;
      out += fmt::format("{:<27} |", label);
      for (const std::string& cls : class_names) {
        const auto c = it->second.all.by_class.find(cls);
        out += fmt::format(
            " {:>14}", c == it->second.all.by_class.end() ? "n/a" : percent(c->second.recall()));
      }
      out += "\n";
    }
  }

  if (r.distance_bins_m.size() >= 2) {
    out += "\nPedestrian recall by distance (m)\n" + fmt::format("{:<27} |", "APPROACH");
    for (std::size_t i = 0; i + 1 < r.distance_bins_m.size(); ++i)
      out += fmt::format(" {:>9}",
                         fmt::format("{:g}-{:g}", r.distance_bins_m[i], r.distance_bins_m[i + 1]));
    out += "\n";
    for (const auto& [name, label] : rows) {
      const auto it = r.sources.find(name);
      if (it == r.sources.end()) continue;
      out += fmt::format("{:<27} |", label);
      for (const Counts& c : it->second.pedestrian.by_distance)
        out += fmt::format(" {:>9}", percent(c.recall()));
      out += "\n";
    }
  }

  out += "\nDEM cells\n";
  if (r.dem_cells) {
    const DemCellCounts& c = *r.dem_cells;
    out += fmt::format(
        "accuracy {}, obstacle recall {}, obstacle precision {} ({} frames, {} observed cells, "
        "{} unknown; {} mixed cells, which a footprint's edge crosses, left out: with them by the "
        "centre rule the accuracy is {})\n",
        percent(c.accuracy()), percent(c.obstacle_recall()), percent(c.obstacle_precision()),
        c.frames, c.observed(), c.unknown, c.mixed, percent(c.centre_accuracy()));
    if (!r.dem_frames_missing.empty())
      out += fmt::format("frames without DEM cells: {}\n", join_frames(r.dem_frames_missing));
  } else {
    out += "not evaluated (no dem/ folder beside the predictions)\n";
  }
  if (!r.missing_in_pred.empty())
    out += fmt::format("\nground-truth frames without a prediction line (not evaluated): {}\n",
                       join_frames(r.missing_in_pred));
  if (!r.missing_in_gt.empty())
    out += fmt::format("prediction frames without ground truth (not evaluated): {}\n",
                       join_frames(r.missing_in_gt));
  for (const std::string& n : r.notes) out += "note: " + n + "\n";
  return out;
}

}  // namespace omni
