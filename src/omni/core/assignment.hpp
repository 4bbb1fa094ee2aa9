#pragma once
// Minimum-cost one-to-one assignment (the Hungarian method, Kuhn-Munkres with row potentials and
// shortest augmenting paths, O(rows^2 * cols)). Hand-written: OpenCV and Eigen have none, and the
// tracker (track association) and the evaluation (IDF1's trajectory assignment) share this one.
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace omni {

// A cost above or equal to this marks a pair that may not be assigned.
inline constexpr double kForbiddenCost = std::numeric_limits<double>::infinity();

// Scratch buffers of hungarian_assign, reused across calls so that a per-frame call allocates
// nothing once they have grown.
struct AssignmentScratch {
  std::vector<double> u, v, minv;
  std::vector<int> p, way;
  std::vector<char> used;
};

// Assigns rows to columns minimising the total cost of the assigned pairs; pairs whose cost is
// kForbiddenCost (or not finite) are never assigned, and a row that could only be assigned through
// one stays unassigned (-1). Any finite costs work (negative ones too): the assignment first
// maximises the number of allowed pairs, then minimises their total cost. Returns row_to_col
// (size rows, -1 for unassigned rows). Either dimension may be 0.
void hungarian_assign(const Eigen::Ref<const Eigen::MatrixXd>& cost, std::vector<int>& row_to_col,
                      AssignmentScratch& scratch);
std::vector<int> hungarian_assign(const Eigen::Ref<const Eigen::MatrixXd>& cost);

}  // namespace omni
