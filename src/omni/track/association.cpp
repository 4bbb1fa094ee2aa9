#include "omni/track/association.hpp"

#include <Eigen/Core>
#include <algorithm>

namespace omni {

void AssociationOptions::check() const {
  require(gate_m > 0, "gate_m", "a positive distance (m)");
  require(footprint_gate_m >= 0, "footprint_gate_m", "a distance >= 0 (m)");
  require(coast_gate_growth_mps >= 0, "coast_gate_growth_mps", "a speed >= 0 (m/s)");
  require(max_gate_m >= gate_m, "max_gate_m", "a distance >= gate_m (m)");
  require(last_centre_penalty_m >= 0, "last_centre_penalty_m", "a distance >= 0 (m)");
  require(class_mismatch_penalty_m >= 0, "class_mismatch_penalty_m", "a distance >= 0 (m)");
}

namespace {

// Pair cost (m): the centre distance; for a pair within the footprint gate only, the centre gate
// plus the footprint's distance. kForbiddenCost outside both gates.
double pair_cost(const Eigen::Vector2d& predicted, const Cuboid& d, double gate_m,
                 double footprint_gate_m, bool centre_distance_only) {
  const double dc = (predicted - d.center.head<2>()).norm();
  const double df = d.footprint_distance(predicted);
  if (!(dc <= gate_m || df <= footprint_gate_m)) return kForbiddenCost;
  return centre_distance_only ? dc : std::min(dc, gate_m + df);
}

}  // namespace

void associate(const std::vector<Eigen::Vector2d>& predicted, const std::vector<Cuboid>& detections,
               const AssociationOptions& o, std::vector<int>& track_to_det, AssociationScratch& s,
               const std::vector<double>& missed_s, const std::vector<ObjectClass>& track_classes,
               const std::vector<ObjectClass>& detection_classes,
               const std::vector<Eigen::Vector2d>& last_centres) {
  const bool classes = o.coast_gate_same_class &&
                       int(track_classes.size()) == int(predicted.size()) &&
                       detection_classes.size() == detections.size();
  const int rows = int(predicted.size()), cols = int(detections.size());
  const auto widening = [&](int r) {
    if (std::size_t(r) >= missed_s.size() || !(missed_s[r] > 0)) return 0.0;
    return std::min(o.coast_gate_growth_mps * missed_s[r], o.max_gate_m - o.gate_m);
  };
  const auto widens = [&](int r, int c) {
    return widening(r) > 0 && (!classes || track_classes[r] == detection_classes[c]);
  };
  const bool last = o.last_centre_gate && last_centres.size() == predicted.size();
  const bool classes_known =
      int(track_classes.size()) == rows && int(detection_classes.size()) == cols;
  // A pair's cost through the gates (gate_m, footprint_gate_m) around the prediction and, with
  // last_centre_gate, around the last centre (plus the penalty).
  const auto cost_of = [&](int r, int c, double gate_m, double footprint_gate_m, bool centre_only) {
    if (!o.footprint_gate_pedestrians && classes_known && track_classes[r] == ObjectClass::kPedestrian)
      footprint_gate_m = -1;  // no footprint lies closer than that: the centre gates only
    double k = pair_cost(predicted[r], detections[c], gate_m, footprint_gate_m, centre_only);
    const bool person_only = o.last_centre_same_class && classes_known &&
                             track_classes[r] == ObjectClass::kPedestrian &&
                             detection_classes[c] != ObjectClass::kPedestrian;
    if (last && !person_only)
      k = std::min(
          k, pair_cost(last_centres[r], detections[c], gate_m, footprint_gate_m, centre_only) +
                 o.last_centre_penalty_m);
    if (o.class_mismatch_penalty_m > 0 && classes_known && track_classes[r] != detection_classes[c])
      k += o.class_mismatch_penalty_m;
    return k;
  };

  if (o.max_pairs) {
    // One assignment over all pairs, the number of pairs first.
    s.cost.resize(std::size_t(rows) * cols);
    Eigen::Map<Eigen::MatrixXd> cost(s.cost.data(), rows, cols);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const double w = widens(r, c) ? widening(r) : 0.0;
        cost(r, c) = cost_of(r, c, o.gate_m + w, o.footprint_gate_m + w, true);
      }
    hungarian_assign(cost, track_to_det, s.assignment);
    return;
  }

  // Two rounds: the plain gates for every track, then the widened gates for the tracks that
  // missed frames and are still unassigned, on the detections left. In each round a track left
  // unassigned costs the round's whole gate (centre plus footprint gate, plus the last-centre
  // penalty with last_centre_gate), the largest pair cost,
  // so the assignment takes one close pair rather than a chain of far ones, and a track that
  // coasted never takes a detection that a recently detected track's plain gate holds.
  track_to_det.assign(rows, -1);
  std::vector<int>& rs = s.rows;
  std::vector<int>& cs = s.cols;
  for (int round = 0; round < 2; ++round) {
    rs.clear();
    cs.clear();
    for (int r = 0; r < rows; ++r)
      if (track_to_det[r] < 0 && (round == 0 || widening(r) > 0)) rs.push_back(r);
    std::vector<char>& taken = s.taken;
    taken.assign(cols, 0);
    for (int t : track_to_det)
      if (t >= 0) taken[t] = 1;
    for (int c = 0; c < cols; ++c)
      if (!taken[c]) cs.push_back(c);
    if (rs.empty() || cs.empty()) continue;
    const int nr = int(rs.size()), nc = int(cs.size());
    s.cost.resize(std::size_t(nr) * (nc + nr));
    Eigen::Map<Eigen::MatrixXd> cost(s.cost.data(), nr, nc + nr);
    cost.rightCols(nr).setConstant(kForbiddenCost);
    for (int i = 0; i < nr; ++i) {
      const int r = rs[i];
      const double w = round == 0 ? 0.0 : widening(r);
      // Unassigned: the largest cost of a pair.
      cost(i, nc + i) = o.gate_m + o.footprint_gate_m + 2 * w +
                        (last ? o.last_centre_penalty_m : 0.0) +
                        (classes_known ? o.class_mismatch_penalty_m : 0.0);
      for (int j = 0; j < nc; ++j) {
        const int c = cs[j];
        cost(i, j) = round == 1 && !widens(r, c)
                         ? kForbiddenCost
                         : cost_of(r, c, o.gate_m + w, o.footprint_gate_m + w, false);
      }
    }
    hungarian_assign(cost, s.round_match, s.assignment);
    for (int i = 0; i < nr; ++i)
      if (s.round_match[i] >= 0 && s.round_match[i] < nc)
        track_to_det[rs[i]] = cs[s.round_match[i]];
  }
}

}  // namespace omni
