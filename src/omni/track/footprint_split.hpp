#pragma once
// Splits one detection's footprint among the objects that merged into it (docs/tracking.md,
// "Merges"): two people walking side by side whose DEM clusters touch, a person standing against
// a rack, two AGVs that meet. The tracker knows where each object should be (its track's
// prediction) and how large it is (its track's last footprint); the detection's contour is cut
// between each pair of them, so that every track gets its own part of the cluster as its
// measurement instead of the cluster's centre, which lies between the objects.
//
// The cut between objects i and j is the line perpendicular to c_j - c_i (their predicted centres)
// that divides the distance L = |c_j - c_i| in proportion to their extents along it: at
// L r_i / (r_i + r_j) from c_i, where r is the half-extent of the object's footprint (its cuboid)
// along c_j - c_i. Two equal people are cut half-way; a person beside an AGV's flank is cut near
// the person. Object i's piece is the contour clipped by its cuts against every other object
// (Sutherland-Hodgman against half-planes; a concave contour may give a piece with a
// zero-width bridge, whose area and bounds are still right).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "omni/core/cuboid.hpp"

namespace omni {

// One object's claim on the footprint: its predicted centre and its last footprint's size and
// yaw (m, rad; the cuboid's x/y size along/across yaw), in the contour's frame.
struct SplitSeed {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d size = Eigen::Vector2d::Zero();
  double yaw = 0;
};

struct FootprintPiece {
  std::vector<Eigen::Vector2d> polygon;  // the piece's contour, m
  std::vector<std::uint8_t> visible;     // per vertex: the contour's flag; 0 on a cut vertex
  double area_m2 = 0;
};

// The half-extent (m) of a footprint of this size and yaw along the unit direction u.
double half_extent_along(const Eigen::Vector2d& size, double yaw, const Eigen::Vector2d& u);

// One piece per seed, in seed order (empty polygon, area 0 where the seed's cell misses the
// contour). visible: per contour vertex (1 = seen), may be empty (all seen). Seeds closer than
// 1 mm to each other share no cut (both get the contour on the far sides of the others).
void split_footprint(const std::vector<Eigen::Vector2d>& contour,
                     const std::vector<std::uint8_t>& visible, const std::vector<SplitSeed>& seeds,
                     std::vector<FootprintPiece>& pieces);

// The rectangle of the given yaw (rad) around a piece's contour: its centre and size in x/y
// (length along yaw, width across), m.
void piece_bounds(const std::vector<Eigen::Vector2d>& polygon, double yaw, Eigen::Vector2d& centre,
                  Eigen::Vector2d& size);

}  // namespace omni
