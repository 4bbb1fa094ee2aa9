#include "omni/track/association.hpp"

#include <Eigen/Core>

namespace omni {

void AssociationOptions::check() const {
  require(gate_m > 0, "gate_m", "a positive distance (m)");
  require(footprint_gate_m >= 0, "footprint_gate_m", "a distance >= 0 (m)");
}

void associate(const std::vector<Eigen::Vector2d>& predicted, const std::vector<Cuboid>& detections,
               const AssociationOptions& o, std::vector<int>& track_to_det,
               AssociationScratch& s) {
  const int rows = int(predicted.size()), cols = int(detections.size());
  s.cost.resize(std::size_t(rows) * cols);
  Eigen::Map<Eigen::MatrixXd> cost(s.cost.data(), rows, cols);
  for (int c = 0; c < cols; ++c) {
    const Cuboid& d = detections[c];
    const Eigen::Vector2d centre = d.center.head<2>();
    for (int r = 0; r < rows; ++r) {
      const double dc = (predicted[r] - centre).norm();
      const bool gated = dc <= o.gate_m || d.footprint_distance(predicted[r]) <= o.footprint_gate_m;
      cost(r, c) = gated ? dc : kForbiddenCost;
    }
  }
  hungarian_assign(cost, track_to_det, s.assignment);
}

}  // namespace omni
