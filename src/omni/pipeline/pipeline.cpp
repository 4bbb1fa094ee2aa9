#include "omni/pipeline/pipeline.hpp"

#include <numbers>

#include "omni/dem/ground_evidence.hpp"
#include "omni/stereo/depth_cloud.hpp"

namespace omni {

namespace {

// The front end also keeps the weak matches, which process() then sets apart.
StereoFrontendOptions frontend_options(const PipelineOptions& o) {
  StereoFrontendOptions s = o.stereo;
  if (o.weak_ground_confidence > 0) s.cloud.min_confidence = o.weak_ground_confidence;
  return s;
}

// Moves the points below min_confidence into weak, keeping both in their order (the DEM's sums
// then add up in the same order as without weak evidence). Each point is written to both and
// only the right count advances: confident and weak points interleave, and a branch on each
// would mispredict half the time.
void split_weak(PointCloud& cloud, double min_confidence, PointCloud& weak) {
  std::vector<CloudPoint>& pts = cloud.points;
  weak.points.resize(pts.size());
  const float threshold = float(min_confidence);
  std::size_t kept = 0, n_weak = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const CloudPoint p = pts[i];
    const bool confident = p.confidence >= threshold;
    pts[kept] = p;
    weak.points[n_weak] = p;
    kept += confident;
    n_weak += !confident;
  }
  pts.resize(kept);
  weak.points.resize(n_weak);
}

}  // namespace

Pipeline::Pipeline(const Rig& rig, const PipelineOptions& options)
    : rig_(rig), options_(options), stereo_(rig, frontend_options(options)) {
  options_.dem = dem_options_for_rig(rig, options.dem);
  check_options(options_);
}

void Pipeline::process(const FrameRecord& frame, const StereoImages& images, FrameOutput& out,
                       StageTimer* timer, const cv::Mat* oracle_depth) {
  StereoFrontendTiming st;
  Stopwatch sw;
  if (oracle_depth) {
    cloud_from_depth(stereo_.rectifier(), *oracle_depth, options_.stereo.cloud, cloud_);
    st.cloud_ms = sw.ms();
  } else {
    stereo_.process(images.left, images.right, cloud_, &st);
  }
  sw.restart();
  const bool weak_evidence = options_.weak_ground_confidence > 0 && !oracle_depth;
  if (weak_evidence) split_weak(cloud_, options_.stereo.cloud.min_confidence, weak_cloud_);
  build_dem(cloud_, options_.dem, dem_);
  if (weak_evidence) add_ground_evidence(weak_cloud_, dem_, evidence_scratch_);
  const double dem_ms = sw.ms();
  sw.restart();
  std::vector<Obstacle>& dem_hyps = out.result.hypotheses["dem"];
  detector_.detect(dem_, options_.detect, dem_hyps);
  const double detect_ms = sw.ms();
  sw.restart();
  virtual_scan(dem_, options_.scan, scan_);
  const double scan_ms = sw.ms();

  out.result.frame = frame.index;
  out.result.timestamp_ns = frame.timestamp_ns;
  // Until fusion and classification exist, the final list is the DEM's hypotheses.
  out.result.obstacles = dem_hyps;
  out.scan.frame = frame.index;
  out.scan.timestamp_ns = frame.timestamp_ns;
  out.scan.bearing_step_deg = scan_.bearing_step_rad * 180.0 / std::numbers::pi;
  out.scan.origin = {options_.scan.origin_m[0], options_.scan.origin_m[1]};
  out.scan.ranges = scan_.range_m;
  dem_to_cells(dem_, out.cells);

  if (timer) {
    if (!oracle_depth) {
      timer->add("rectify", st.rectify_ms);
      timer->add("match", st.match_ms);
    }
    timer->add("cloud", st.cloud_ms);
    timer->add("dem", dem_ms);
    timer->add("detect", detect_ms);
    timer->add("scan", scan_ms);
  }
}

void dem_to_cells(const Dem& dem, DemCells& out) {
  out.x_min = dem.origin().x();
  out.y_min = dem.origin().y();
  out.cell_m = dem.cell_size();
  out.states.create(dem.rows(), dem.cols(), CV_8U);
  for (int row = 0; row < dem.rows(); ++row) {
    auto* p = out.states.ptr<std::uint8_t>(row);
    for (int col = 0; col < dem.cols(); ++col) {
      const int i = dem.index(col, row);
      p[col] = dem.in_aoi(i) ? std::uint8_t(dem.state(i)) : std::uint8_t(DemCellState::kOutside);
    }
  }
}

}  // namespace omni
