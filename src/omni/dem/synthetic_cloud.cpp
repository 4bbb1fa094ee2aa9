#include "omni/dem/synthetic_cloud.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "omni/core/random.hpp"

namespace omni {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Ray parameter of the first hit of the ray o + t d (t > 0) with an oriented box, or +inf.
double hit_box(const Cuboid& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double c = std::cos(b.yaw), s = std::sin(b.yaw);
  const Eigen::Vector3d rel = o - b.center;
  const Eigen::Vector3d lo(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
  const Eigen::Vector3d ld(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  double t0 = 0.0, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    const double h = b.size[k] / 2;
    if (std::abs(ld[k]) < 1e-12) {
      if (std::abs(lo[k]) > h) return kInf;
      continue;
    }
    double ta = (-h - lo[k]) / ld[k], tb = (h - lo[k]) / ld[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return kInf;
  }
  return t0 > 0 ? t0 : kInf;
}

double hit_cylinder(const SynthCylinder& cy, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = kInf;
  const double top = cy.base.z() + cy.height;
  // Top disc.
  if (std::abs(d.z()) > 1e-12) {
    const double t = (top - o.z()) / d.z();
    if (t > 0) {
      const Eigen::Vector3d p = o + t * d;
      if ((p.head<2>() - cy.base.head<2>()).squaredNorm() <= cy.radius * cy.radius) best = t;
    }
  }
  // Side: |o.xy + t d.xy - c|^2 = r^2, nearest root with the hit between base and top.
  const Eigen::Vector2d q = o.head<2>() - cy.base.head<2>(), dd = d.head<2>();
  const double a = dd.squaredNorm(), b = 2 * q.dot(dd), c = q.squaredNorm() - cy.radius * cy.radius;
  const double disc = b * b - 4 * a * c;
  if (a > 1e-12 && disc >= 0) {
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    const double z = o.z() + t * d.z();
    if (t > 0 && z >= cy.base.z() && z <= top) best = std::min(best, t);
  }
  return best;
}

}  // namespace

void make_synthetic_cloud(const SyntheticScene& sc, PointCloud& out) {
  out.points.clear();
  SplitMix64 rng{sc.seed * 0x2545F4914F6CDD1DULL + 3};
  const Eigen::Vector3d cam(0.0, 0.0, sc.camera_height_m);
  const int n = sc.grid_half_size;
  const double theta_max = sc.theta_max_deg * std::numbers::pi / 180.0;
  const double step = theta_max / n;
  const double ga = sc.ground[0], gb = sc.ground[1], gc = sc.ground[2];
  for (int v = -n; v <= n; ++v) {
    for (int u = -n; u <= n; ++u) {
      const double r = std::sqrt(double(u) * u + double(v) * v);
      if (r > n) continue;
      const double theta = r * step, phi = std::atan2(double(v), double(u));
      const Eigen::Vector3d d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              -std::cos(theta));
      // Ground: cam.z + t d.z = a t d.x + b t d.y + c.
      const double den = d.z() - ga * d.x() - gb * d.y();
      double t = den < -1e-9 ? (gc - cam.z()) / den : kInf;
      for (const Cuboid& b : sc.boxes) t = std::min(t, hit_box(b, cam, d));
      for (const SynthCylinder& cy : sc.cylinders) t = std::min(t, hit_cylinder(cy, cam, d));
      if (!std::isfinite(t)) continue;
      const Eigen::Vector3d exact = cam + t * d;
      if (std::abs(exact.x()) > sc.extent_m[0] || std::abs(exact.y()) > sc.extent_m[1]) continue;
      bool in_hole = false;
      for (const auto& h : sc.holes)
        in_hole |= exact.x() >= h[0] && exact.x() <= h[1] && exact.y() >= h[2] && exact.y() <= h[3];
      if (in_hole) continue;
      const double sigma = sc.noise_base_m + sc.noise_quad_per_m * t * t;
      const Eigen::Vector3d p = cam + (t + sigma * rng.gauss()) * d;
      CloudPoint cp;
      cp.p_vehicle = p.cast<float>();
      cp.u = static_cast<std::uint16_t>(u + n);
      cp.v = static_cast<std::uint16_t>(v + n);
      out.points.push_back(cp);
    }
  }
}

}  // namespace omni
