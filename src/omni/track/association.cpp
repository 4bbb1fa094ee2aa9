#include "omni/track/association.hpp"

#include <Eigen/Core>
#include <algorithm>

namespace omni {

void AssociationOptions::check() const {
  require(gate_m > 0, "gate_m", "a positive distance (m)");
  require(footprint_gate_m >= 0, "footprint_gate_m", "a distance >= 0 (m)");
  require(coast_gate_growth_mps >= 0, "coast_gate_growth_mps", "a speed >= 0 (m/s)");
  require(max_gate_m >= gate_m, "max_gate_m", "a distance >= gate_m (m)");
}

void associate(const std::vector<Eigen::Vector2d>& predicted, const std::vector<Cuboid>& detections,
               const AssociationOptions& o, std::vector<int>& track_to_det,
               AssociationScratch& s, const std::vector<double>& missed_s,
               const std::vector<ObjectClass>& track_classes,
               const std::vector<ObjectClass>& detection_classes) {
  const bool classes = o.coast_gate_same_class && int(track_classes.size()) == int(predicted.size()) &&
                       detection_classes.size() == detections.size();
  const int rows = int(predicted.size()), cols = int(detections.size());
  s.cost.resize(std::size_t(rows) * cols);
  Eigen::Map<Eigen::MatrixXd> cost(s.cost.data(), rows, cols);
  for (int c = 0; c < cols; ++c) {
    const Cuboid& d = detections[c];
    const Eigen::Vector2d centre = d.center.head<2>();
    for (int r = 0; r < rows; ++r) {
      const double dc = (predicted[r] - centre).norm();
      double widen = 0;
      if (std::size_t(r) < missed_s.size() && missed_s[r] > 0)
        widen = std::min(o.coast_gate_growth_mps * missed_s[r], o.max_gate_m - o.gate_m);
      const double df = d.footprint_distance(predicted[r]);
      bool gated = dc <= o.gate_m || df <= o.footprint_gate_m;
      if (!gated && widen > 0 && (!classes || track_classes[r] == detection_classes[c]))
        gated = dc <= o.gate_m + widen || df <= o.footprint_gate_m + widen;
      cost(r, c) = gated ? dc : kForbiddenCost;
    }
  }
  hungarian_assign(cost, track_to_det, s.assignment);
}

}  // namespace omni
