#pragma once
// Detection and DEM-cell evaluation against simulator ground truth (docs/evaluation.md): the
// matching rule, the per-source recall/precision of the paper's Table II, per-distance recall and
// DEM cell accuracy.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/io/dem_file.hpp"
#include "omni/io/ground_truth.hpp"
#include "omni/io/results.hpp"

namespace omni {

struct EvalOptions {
  double aoi_radius_x_m = 11.0;     // m, (0, 100]: area-of-interest ellipse radius along x
  double aoi_radius_y_m = 4.0;      // m, (0, 100]: ellipse radius along y
  double aoi_center_x_m = 0.0;      // m: ellipse centre in the vehicle frame
  double aoi_center_y_m = 0.0;      // m
  double min_visible = 0.5;         // [0, 1]: a GT object counts when this visible in either camera
  double pedestrian_match_m = 0.5;  // m, > 0: centre distance within which a pedestrian matches
  double object_match_m = 1.0;      // m, > 0: the same for every other class
  // Sources whose hypotheses carry no class (every hypothesis counts in the pedestrian row).
  std::vector<std::string> class_agnostic_sources = {"dem"};
  // m, increasing, >= 2 values: edges of the distance bins of the per-distance recall
  // (ground-plane distance of the GT centre from the vehicle origin).
  std::vector<double> distance_bins_m = {0, 2, 4, 6, 8, 11};
  // m, >= 0: a false positive is put with the GT object whose footprint lies nearest its centre,
  // when within this distance ("none" beyond): what the false positives are made of.
  double fp_near_m = 0.35;
  // A prediction that matches no GT object and whose centre lies outside the area of interest is
  // ignored rather than false: the region is not measured, as a GT object there does not count.
  // false: it is a false positive (wherever a detector looks).
  bool ignore_outside_predictions = true;
  // Sources that detect pedestrians only (the window detector): every hypothesis is one of the
  // detector's pedestrian proposals, so their pedestrian row counts them all, whatever class a
  // later classifier gave them (Table II's detector alone). When a classifier relabelled them
  // (a class other than pedestrian, or a score of another class, on any hypothesis), the source
  // is scored a second time, as "<source>+classifier", with the classes it gave.
  std::vector<std::string> pedestrian_detector_sources = {"window"};
  // Model score units, > 0: the step of the thresholds of the recall-vs-precision curve of a
  // pedestrian detector's hypotheses (their window.score), multiples of it from the lowest score
  // kept in the results up to the highest (at most kMaxCurvePoints points; a wider step if more).
  double curve_step = 1.0;

  template <class V>
  void visit(V& v) {
    v("aoi_radius_x_m", aoi_radius_x_m, "m, (0, 100], area-of-interest ellipse radius along x");
    v("aoi_radius_y_m", aoi_radius_y_m, "m, (0, 100], ellipse radius along y");
    v("aoi_center_x_m", aoi_center_x_m, "m, ellipse centre x in the vehicle frame");
    v("aoi_center_y_m", aoi_center_y_m, "m, ellipse centre y in the vehicle frame");
    v("min_visible", min_visible, "[0, 1], visible fraction (either camera) for a GT to count");
    v("pedestrian_match_m", pedestrian_match_m, "m, > 0, pedestrian centre match distance");
    v("object_match_m", object_match_m, "m, > 0, other objects' centre match distance");
    v("class_agnostic_sources", class_agnostic_sources, "sources whose hypotheses carry no class");
    v("distance_bins_m", distance_bins_m, "m, increasing bin edges for per-distance recall");
    v("fp_near_m", fp_near_m, "m, >= 0, a false positive within this of a GT footprint is near it");
    v("ignore_outside_predictions", ignore_outside_predictions,
      "an unmatched prediction outside the area of interest is ignored, not false");
    v("pedestrian_detector_sources", pedestrian_detector_sources,
      "sources that detect pedestrians only: each hypothesis is a pedestrian proposal");
    v("curve_step", curve_step, "model score, > 0, threshold step of the detector's curve");
  }
  void check() const;
};

// Whether a ground-plane point lies inside the area-of-interest ellipse (boundary included).
bool inside_area_of_interest(const Eigen::Vector2d& xy, const EvalOptions& o);
// Whether the prediction's ground-plane centre lies on the footprint of a GT structure (racks,
// walls, pillars).
bool on_structure(const Obstacle& p, const std::vector<GtObject>& gt);
// Whether an unmatched prediction is ignored rather than false: its centre on a structure
// footprint, or (ignore_outside_predictions) outside the area of interest.
bool unmatched_is_ignored(const Obstacle& p, const std::vector<GtObject>& gt, const EvalOptions& o);
// Whether a GT object counts towards recall: not structure, centre inside the area of interest,
// at least min_visible visible in either camera.
bool counts_towards_recall(const GtObject& g, const EvalOptions& o);
// The class name of the GT object (structure included) whose footprint lies nearest the
// prediction's ground-plane centre, within o.fp_near_m; "none" when there is none that near.
std::string nearest_gt_class(const Obstacle& p, const std::vector<GtObject>& gt,
                             const EvalOptions& o);
// Whether prediction p and GT object g may be matched (before the one-to-one assignment).
bool can_match(const Obstacle& p, const GtObject& g, const EvalOptions& o);

// One-to-one greedy matching by ground-plane centre distance, closest pairs first (ties broken by
// prediction then GT index, so it is deterministic). Returns, per prediction, the index of its GT
// object or -1.
std::vector<int> greedy_match(const std::vector<Obstacle>& preds, const std::vector<GtObject>& gt,
                              const EvalOptions& o);

enum class Outcome { kTruePositive, kFalsePositive, kIgnored, kNotCounted };

struct Counts {
  std::int64_t tp = 0, fp = 0, fn = 0;
  std::int64_t ignored = 0;  // predictions neither true nor false positives
  // NaN when undefined (nothing to find / nothing claimed): reports write null and "n/a", so an
  // empty output never looks perfect and an empty scene never looks bad.
  double recall() const;
  double precision() const;
  Counts& operator+=(const Counts& c);
};

// One table row ("all" or "pedestrian") of one source.
struct RowResult {
  Counts counts;
  std::vector<Counts> by_distance;         // one per distance bin (tp and fn only)
  std::map<std::string, Counts> by_class;  // GT class name -> tp and fn (recall per class)
  // False positives by the class of the GT object nearest them (EvalOptions::fp_near_m), "none"
  // when no footprint is that near: pieces of an AGV, rack smear, phantoms.
  std::map<std::string, std::int64_t> fp_near;
};

// The outcome of one frame for one source. pred_outcome: per prediction, for the "all" row and
// for the pedestrian row (kNotCounted: a class-aware source's non-pedestrian prediction).
struct FrameSourceResult {
  std::vector<int> match;             // per prediction, GT index or -1 (the "all"-row matching)
  std::vector<int> pedestrian_match;  // the same for the pedestrian row
  std::vector<Outcome> all_outcome, pedestrian_outcome;
  RowResult all, pedestrian;
};

FrameSourceResult evaluate_frame(const std::vector<Obstacle>& preds,
                                 const std::vector<GtObject>& gt, const EvalOptions& o,
                                 bool class_aware);

struct SourceResult {
  bool class_aware = true;
  std::int64_t frames = 0;       // frames in which the source wrote hypotheses
  std::int64_t predictions = 0;  // all its hypotheses in those frames
  RowResult all, pedestrian;
};

// DEM cells: observed (ground or obstacle) cells inside the area of interest against GT. A cell
// is truly obstacle when GT footprints (structure included) cover all of it, truly ground when they
// cover none of it; a cell a footprint's edge crosses is mixed: at 0.1 m neither answer is wrong,
// so mixed cells are counted apart and left out of the confusion counts. The centre rule (a cell
// is obstacle when its centre lies inside a footprint, mixed cells included) is kept for reference.
struct DemCellCounts {
  std::int64_t frames = 0;
  std::int64_t obstacle_tp = 0, obstacle_fp = 0, obstacle_fn = 0, ground_tn = 0;  // pure cells
  std::int64_t mixed = 0;           // observed cells a footprint's edge crosses
  std::int64_t centre_correct = 0;  // observed cells right by the centre rule, mixed included
  std::int64_t unknown = 0;         // cells inside the area of interest without a state
  std::int64_t observed() const { return obstacle_tp + obstacle_fp + obstacle_fn + ground_tn; }
  double accuracy() const;
  double obstacle_recall() const;
  double obstacle_precision() const;
  double centre_accuracy() const;  // over observed() + mixed
  DemCellCounts& operator+=(const DemCellCounts& c);
};

DemCellCounts evaluate_dem_cells(const DemCells& cells, const std::vector<GtObject>& gt,
                                 const EvalOptions& o);

// One point of a detector's recall-vs-precision curve: its pedestrian row (Table II, the detector
// alone) when only the hypotheses whose window.score is at least threshold are kept.
struct CurvePoint {
  double threshold = 0;  // model score (half log-odds)
  Counts counts;
};
constexpr int kMaxCurvePoints = 200;

struct EvalReport {
  std::int64_t frames = 0;  // frames in both GT and prediction
  // GT objects over the evaluated frames: counting towards recall (pedestrians among them), and
  // not counting (structure, hidden, outside the area of interest).
  std::int64_t gt_counted = 0, gt_pedestrians_counted = 0, gt_not_counted = 0;
  std::vector<std::int64_t> missing_in_pred;     // GT frames without a prediction line
  std::vector<std::int64_t> missing_in_gt;       // prediction lines without a GT frame
  std::map<std::string, SourceResult> sources;   // "fused", "dem", "window", ...
  // Per pedestrian-detector source with scored windows: its curve over the detector threshold,
  // thresholds increasing (EvalOptions::curve_step). Hypotheses without a window always count.
  std::map<std::string, std::vector<CurvePoint>> curves;
  std::optional<DemCellCounts> dem_cells;        // when DEM cell images were available
  std::vector<std::int64_t> dem_frames_missing;  // evaluated frames without a DEM image
  std::vector<double> distance_bins_m;
  double fp_near_m = 0;  // EvalOptions::fp_near_m, for the false-positive table
  std::vector<std::string> notes;  // skipped bad lines and the like
  // With details requested: one JSON object per evaluated frame listing, per source and row, the
  // true positives (prediction index, GT id, distance), false positives (prediction index, id,
  // centre), ignored predictions and false negatives (GT id, class, centre): where a detector
  // fails, for whoever tunes it.
  std::vector<nlohmann::json> details;
};

// The DEM cells of a frame, or nullopt when there are none.
using DemCellsLoader = std::function<std::optional<DemCells>(std::int64_t frame)>;

// Evaluates every frame present in both lists (matched by frame index). Sources: "fused" (the
// obstacles list) and every hypotheses key that appears in any frame.
EvalReport evaluate(const std::vector<GtFrame>& gt, const std::vector<ResultFrame>& pred,
                    const EvalOptions& o, const DemCellsLoader& dem = {}, bool details = false);

// What evaluate_files reads: the GT and prediction lists, the prediction lines skipped as bad
// ("file:line: what is wrong"), and the DEM cells of <folder of pred_path>/dem when it exists.
// Read once, they serve every evaluation of a run (detection, tracking).
struct EvalInputs {
  std::vector<GtFrame> gt;
  std::vector<ResultFrame> pred;
  std::vector<std::string> bad_lines;
  DemCellsLoader dem;
};
EvalInputs read_eval_inputs(const std::string& gt_path, const std::string& pred_path,
                            bool skip_bad_lines = false);
// evaluate() on inputs read by read_eval_inputs, the skipped lines noted in the report.
EvalReport evaluate_inputs(const EvalInputs& in, const EvalOptions& o, bool details = false);

// Reads the files and evaluates: gt_path is a sequence folder (its gt/objects.jsonl is used) or an
// objects.jsonl; the DEM cells come from <folder of pred_path>/dem when that folder exists.
// skip_bad_lines: a malformed prediction line is noted in the report and skipped rather than an
// error. Throws omni::Error naming the file for missing or corrupt input.
EvalReport evaluate_files(const std::string& gt_path, const std::string& pred_path,
                          const EvalOptions& o, bool skip_bad_lines = false, bool details = false);

// The thresholds of a curve over these scores: multiples of step from the lowest score's (rounded
// down) to the highest score, step widened to keep at most kMaxCurvePoints. Empty without scores.
std::vector<double> curve_thresholds(const std::vector<double>& scores, double step);

nlohmann::json to_json(const EvalReport& r);
// The detector's curves as a text table (empty when there is none).
std::string format_curves(const EvalReport& r);
// The Table II style text table (and the DEM cell accuracy) for the terminal.
std::string format_report(const EvalReport& r);

}  // namespace omni
