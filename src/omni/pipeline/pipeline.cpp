#include "omni/pipeline/pipeline.hpp"

#include <numbers>

#include "omni/dem/ground_evidence.hpp"
#include "omni/stereo/depth_cloud.hpp"

namespace omni {

Pipeline::Pipeline(const Rig& rig, const PipelineOptions& options)
    : rig_(rig), options_(options), stereo_(rig, options.stereo), tracker_(options.track) {
  options_.dem = dem_options_for_rig(rig, options.dem);
  check_options(options_);
}

void Pipeline::process(const FrameRecord& frame, const StereoImages& images, FrameOutput& out,
                       StageTimer* timer, const cv::Mat* oracle_depth) {
  StereoFrontendTiming st;
  Stopwatch sw;
  // Exact depth has no uncertain matches, so no weak evidence either.
  const bool weak = options_.weak_ground_confidence > 0 && !oracle_depth;
  if (oracle_depth) {
    cloud_from_depth(stereo_.rectifier(), *oracle_depth, options_.stereo.cloud, cloud_);
    st.cloud_ms = sw.ms();
  } else {
    stereo_.process(images.left, images.right, cloud_, &st, weak ? &weak_cloud_ : nullptr,
                    options_.weak_ground_confidence);
  }
  sw.restart();
  build_dem(cloud_, options_.dem, dem_);
  if (weak) add_ground_evidence(weak_cloud_, dem_, evidence_scratch_);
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
  // Tracking, on the final list only: the hypotheses keep their per-frame ids.
  sw.restart();
  pose_event_ = tracker_.update(frame.timestamp_ns, frame.has_pose ? &frame.world_from_vehicle : nullptr,
                                out.result.obstacles);
  const double track_ms = sw.ms();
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
    timer->add("track", track_ms);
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
