// Test oracle (test code only): the exact contact model of two tubes with parallel axes, and the
// two local contact features of a tilted inner pipe (tip rim on the bore, mouth rim on the inner
// pipe's surface) computed on the true circles and cylinders.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "hapticsim/geometry/pipe.hpp"

namespace hapticsim::testing {

struct AnalyticContact {
  double signed_depth_m;  // > 0 penetration (minimum translation distance), < 0 separation
  bool axial;             // the minimum translation is along the axis (rim face) rather than radial
  double radial_depth_m;
  double axial_depth_m;
};

// Inner pipe tip centre at x = tip_x_m on O's axis line, its axis offset from O's axis by
// offset_m (distance in the y–z plane), both axes parallel to +x.
inline AnalyticContact AnalyticTubeContact(const PipeScene& scene, double tip_x_m, double offset_m) {
  const PipeSceneParams& p = scene.params();
  const double rb = p.outer.bore_radius_m;
  const double ro = scene.outer_surface_radius_m();
  const double ao = p.inner.outer_radius_m;
  const double d = offset_m;
  // Axial: push back out of the mouth by tip_x, or forward until the back end clears x = L.
  const double axial = std::min(tip_x_m, p.outer.length_m - (tip_x_m - p.inner.length_m));
  // Radial (2-D annuli): separate by moving the inner ring inside the bore (d + a_o - R_b) or
  // fully outside the outer ring (R_o + a_o - d); the small ring cannot swallow the large one.
  const double radial = std::min(d + ao - rb, ro + ao - d);
  AnalyticContact c;
  c.axial_depth_m = axial;
  c.radial_depth_m = radial;
  c.signed_depth_m = std::min(axial, radial);
  c.axial = axial < radial;
  return c;
}

// Inner pipe pose in frame O: its axis tilted by tilt_rad from +x towards the azimuth tilt_dir_rad
// (0 = +y, pi/2 = +z), rolled about its own axis by roll_rad, tip centre at `tip`.
inline Eigen::Isometry3d TiltedPose(const Eigen::Vector3d& tip, double tilt_rad, double tilt_dir_rad, double roll_rad) {
  const Eigen::Vector3d axis(std::cos(tilt_rad), std::sin(tilt_rad) * std::cos(tilt_dir_rad),
                             std::sin(tilt_rad) * std::sin(tilt_dir_rad));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), axis) *
                Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = tip;
  return T;
}

// The angle between two vectors in degrees (atan2 of the cross and dot products: accurate near 0).
inline double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / 3.141592653589793;
}

// A random rigid transform: a uniform rotation (a normalised Gaussian quaternion) and a translation
// with standard normal components.
inline Eigen::Isometry3d RandomRigid(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(g(rng), g(rng), g(rng));
  return T;
}

// The tilted oracle's random inner-pipe pose in frame O (the tests of ContactQuery and of the
// contact features): a tilt up to max_tilt_rad towards an azimuth within ±29° of the pressed wall's
// azimuth phi, a random roll, the tip 20-450 mm inside the bore.
//   phase 0: the tip leads towards phi, its rim from 1 mm clear of the bore to 2.5 mm into it;
//   phase 1: the axis crosses the mouth plane offset towards phi and leans away from it, the pipe's
//            surface from 1 mm clear of the mouth rim to 2.5 mm into it.
inline Eigen::Isometry3d RandomTiltedPose(const PipeScene& scene, int phase, double max_tilt_rad,
                                          std::mt19937_64& rng) {
  constexpr double kPi = 3.141592653589793;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double rb = scene.outer_bore_radius_m();
  const double ao = scene.inner_outer_radius_m();
  const double tilt = max_tilt_rad * u01(rng);
  const double phi = 2.0 * kPi * u01(rng);         // azimuth of the pressed wall
  const double tilt_dir = phi + (u01(rng) - 0.5);  // +-29 deg around it
  const double roll = 2.0 * kPi * u01(rng);
  const double tip_x = 0.02 + 0.43 * u01(rng);
  const Eigen::Vector3d radial(0.0, std::cos(phi), std::sin(phi));
  if (phase == 0) {
    const double d = rb - ao * std::cos(tilt) - 0.001 + 0.0035 * u01(rng);
    return TiltedPose(Eigen::Vector3d(tip_x, 0.0, 0.0) + d * radial, tilt, tilt_dir, roll);
  }
  const double e = rb - ao / std::cos(tilt) - 0.001 + 0.0035 * u01(rng);
  Eigen::Isometry3d T = TiltedPose(Eigen::Vector3d::Zero(), tilt, tilt_dir + kPi, roll);
  const Eigen::Vector3d axis = T.linear().col(0);
  T.translation() = e * radial + (tip_x / axis.x()) * axis;
  return T;
}

// One local contact feature of a tilted inner pipe, in frame O.
struct AnalyticFeature {
  bool present = false;  // the feature's deepest point lies where the two tubes can meet there
  double depth_m = -std::numeric_limits<double>::infinity();  // > 0 penetration, < 0 clearance
  Eigen::Vector3d normal_O = Eigen::Vector3d::Zero();         // direction the inner pipe must move to separate
  Eigen::Vector3d point_O = Eigen::Vector3d::Zero();          // the deepest point of the rim circle
};

// Maximises f over one turn: dense sampling, then golden-section search in the best bracket.
inline double MaximiseOverTurn(const std::function<double(double)>& f) {
  constexpr int kSamples = 1440;
  constexpr double kTwoPi = 6.283185307179586;
  int best = 0;
  double best_f = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < kSamples; ++i) {
    const double v = f(kTwoPi * i / kSamples);
    if (v > best_f) {
      best_f = v;
      best = i;
    }
  }
  double a = kTwoPi * (best - 1) / kSamples;
  double b = kTwoPi * (best + 1) / kSamples;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 60; ++it) {
    const double c = b - g * (b - a);
    const double d = a + g * (b - a);
    if (f(c) > f(d)) {
      b = d;
    } else {
      a = c;
    }
  }
  return 0.5 * (a + b);
}

// Tip contact: the inner pipe's tip rim (the circle of radius a_o around the tip centre, in the plane
// normal to its axis) against the bore cylinder of radius R_b. The deepest rim point is the one
// farthest from O's axis; the least translation that frees it is radial there, of length r − R_b
// (the rim's projection is more curved than the bore, so only that point touches after it; the body
// behind the tip is shallower when the pipe leans towards that wall). Present when that point lies
// inside the outer pipe with 5 mm to spare at both ends (no rim-face alternative).
inline AnalyticFeature AnalyticTipRimOnBore(const PipeScene& scene, const Eigen::Isometry3d& T_O_I) {
  const double ao = scene.inner_outer_radius_m();
  const Eigen::Vector3d c = T_O_I.translation();
  const Eigen::Vector3d u = T_O_I.linear().col(1);
  const Eigen::Vector3d v = T_O_I.linear().col(2);
  auto point = [&](double psi) { return Eigen::Vector3d(c + ao * (std::cos(psi) * u + std::sin(psi) * v)); };
  auto radial = [&](double psi) { return point(psi).tail<2>().norm(); };
  AnalyticFeature f;
  f.point_O = point(MaximiseOverTurn(radial));
  const double r = f.point_O.tail<2>().norm();
  f.depth_m = r - scene.outer_bore_radius_m();
  f.normal_O = Eigen::Vector3d(0.0, -f.point_O.y() / r, -f.point_O.z() / r);
  f.present = f.point_O.x() > 0.005 && f.point_O.x() < scene.params().outer.length_m - 0.005;
  return f;
}

// Mouth-edge contact: the outer pipe's mouth rim (the circle of radius R_b in the plane x = 0)
// against the inner pipe's outer cylinder (radius a_o about its axis). The deepest rim point is the
// one nearest to the inner axis; the least translation that frees it is perpendicular to that axis,
// from the point towards its foot on the axis, of length a_o − distance (the cylinder's section is
// more curved than the rim, so only that point touches after it). Present when the foot lies on the
// inner pipe with 5 mm to spare (not beyond its tip or its back end) and the point is not in its
// hollow.
inline AnalyticFeature AnalyticMouthRimOnInner(const PipeScene& scene, const Eigen::Isometry3d& T_O_I) {
  const double rb = scene.outer_bore_radius_m();
  const Eigen::Vector3d c = T_O_I.translation();
  const Eigen::Vector3d a = T_O_I.linear().col(0);
  auto point = [&](double phi) { return Eigen::Vector3d(0.0, rb * std::cos(phi), rb * std::sin(phi)); };
  auto off_axis = [&](double phi) -> Eigen::Vector3d {
    const Eigen::Vector3d w = point(phi) - c;
    return w - w.dot(a) * a;  // from the foot on the axis to the rim point
  };
  AnalyticFeature f;
  const double phi = MaximiseOverTurn([&](double t) { return -off_axis(t).norm(); });
  f.point_O = point(phi);
  const Eigen::Vector3d e = off_axis(phi);
  const double dist = e.norm();
  f.depth_m = scene.inner_outer_radius_m() - dist;
  f.normal_O = -e / dist;
  const double s = (f.point_O - c).dot(a);  // the foot's station along the inner axis (tip at 0)
  f.present = s < -0.005 && s > -scene.params().inner.length_m + 0.005 && dist > scene.inner_hollow_radius_m();
  return f;
}

// Distance from p_O to the outer pipe's wall (x in [0, L], radius in [R_b, R_o]); 0 inside it.
inline double DistanceToOuterWall(const PipeScene& scene, const Eigen::Vector3d& p_O) {
  const double r = p_O.tail<2>().norm();
  const double dx = std::max({0.0, -p_O.x(), p_O.x() - scene.params().outer.length_m});
  const double dr = std::max({0.0, scene.outer_bore_radius_m() - r, r - scene.outer_surface_radius_m()});
  return std::hypot(dx, dr);
}

// Distance from p_O to the inner pipe's wall (x_I in [−length, 0], radius in [a_i, a_o]); 0 inside.
inline double DistanceToInnerWall(const PipeScene& scene, const Eigen::Isometry3d& T_O_I, const Eigen::Vector3d& p_O) {
  const Eigen::Vector3d q = T_O_I.inverse(Eigen::Isometry) * p_O;
  const double r = q.tail<2>().norm();
  const double dx = std::max({0.0, q.x(), -scene.params().inner.length_m - q.x()});
  const double dr = std::max({0.0, scene.inner_hollow_radius_m() - r, r - scene.inner_outer_radius_m()});
  return std::hypot(dx, dr);
}

}  // namespace hapticsim::testing
