#include "hapticsim/geometry/pipe.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/math.hpp"

namespace hapticsim {
namespace {

void RequireSegments(const std::string& field, int value) {
  if (value < 8 || value > 4096) {
    throw std::invalid_argument(field + ": must be in [8, 4096], got " + std::to_string(value));
  }
}

TubePlanks MakePlanks(int count, double inner_radius_m, double outer_radius_m, double x_min_m, double x_max_m) {
  TubePlanks planks;
  const double half_angle = kPi / count;
  planks.inner_apothem_m = inner_radius_m;
  planks.outer_apothem_m = outer_radius_m;
  // Tangential half width sized on the outer face so the outer faces tile the outer polygon; the
  // inner faces then overlap their neighbours inside the wall material, leaving no gaps.
  planks.half_extents_m = Eigen::Vector3d(0.5 * (x_max_m - x_min_m), 0.5 * (outer_radius_m - inner_radius_m),
                                          outer_radius_m * std::tan(half_angle));
  const double r_centre = 0.5 * (inner_radius_m + outer_radius_m);
  const double x_centre = 0.5 * (x_min_m + x_max_m);
  planks.T_pipe_plank.reserve(count);
  for (int k = 0; k < count; ++k) {
    const double theta = 2.0 * kPi * k / count;
    const Eigen::Vector3d radial(0.0, std::cos(theta), std::sin(theta));
    const Eigen::Vector3d tangential(0.0, -std::sin(theta), std::cos(theta));
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear().col(0) = Eigen::Vector3d::UnitX();
    pose.linear().col(1) = radial;
    pose.linear().col(2) = tangential;
    pose.translation() = Eigen::Vector3d(x_centre, 0.0, 0.0) + r_centre * radial;
    planks.T_pipe_plank.push_back(pose);
  }
  return planks;
}

}  // namespace

void PipeSceneParams::Validate() const {
  RequirePositive("outer.bore_radius_m", outer.bore_radius_m);
  RequirePositive("outer.wall_thickness_m", outer.wall_thickness_m);
  RequirePositive("outer.length_m", outer.length_m);
  RequirePositive("inner.outer_radius_m", inner.outer_radius_m);
  RequirePositive("inner.wall_thickness_m", inner.wall_thickness_m);
  RequirePositive("inner.length_m", inner.length_m);
  RequirePositive("pad_depth_m", pad_depth_m);
  RequirePositive("pad_thickness_m", pad_thickness_m);
  RequireSegments("collision_segments", collision_segments);
  RequireSegments("ray_mesh_segments", ray_mesh_segments);
  if (inner.wall_thickness_m >= inner.outer_radius_m) {
    throw std::invalid_argument("inner.wall_thickness_m: must be < inner.outer_radius_m (" +
                                std::to_string(inner.outer_radius_m) + " m), got " +
                                std::to_string(inner.wall_thickness_m));
  }
  if (inner.outer_radius_m >= outer.bore_radius_m) {
    throw std::invalid_argument("inner.outer_radius_m: the inner pipe must fit the bore (outer.bore_radius_m = " +
                                std::to_string(outer.bore_radius_m) + " m), got " +
                                std::to_string(inner.outer_radius_m));
  }
  if (pad_depth_m + pad_thickness_m > outer.length_m) {
    throw std::invalid_argument(
        "pad_depth_m: the pad (depth + thickness = " + std::to_string(pad_depth_m + pad_thickness_m) +
        " m) must lie inside the outer pipe (outer.length_m = " + std::to_string(outer.length_m) + " m), got " +
        std::to_string(pad_depth_m));
  }
  if (inner.length_m <= pad_depth_m) {
    throw std::invalid_argument("inner.length_m: must exceed pad_depth_m (" + std::to_string(pad_depth_m) +
                                " m) so the handle end stays outside the outer pipe, got " +
                                std::to_string(inner.length_m));
  }
}

PipeScene::PipeScene(const PipeSceneParams& params) : params_(params) {
  params_.Validate();
  outer_planks_ = MakePlanks(params_.collision_segments, params_.outer.bore_radius_m, outer_surface_radius_m(), 0.0,
                             params_.outer.length_m);
  inner_planks_ = MakePlanks(params_.collision_segments, inner_hollow_radius_m(), params_.inner.outer_radius_m,
                             -params_.inner.length_m, 0.0);
}

TriangleMesh PipeScene::OuterPipeMesh() const {
  const int n = params_.ray_mesh_segments;
  const double rb = params_.outer.bore_radius_m;
  const double ro = outer_surface_radius_m();
  const double length = params_.outer.length_m;
  TriangleMesh mesh;
  mesh.vertices_m.reserve(4 * n);
  // Ring order: 0 bore @ x=0, 1 bore @ x=L, 2 outer @ x=0, 3 outer @ x=L.
  const double xs[4] = {0.0, length, 0.0, length};
  const double rs[4] = {rb, rb, ro, ro};
  for (int ring = 0; ring < 4; ++ring) {
    for (int k = 0; k < n; ++k) {
      const double theta = 2.0 * kPi * k / n;
      mesh.vertices_m.emplace_back(xs[ring], rs[ring] * std::cos(theta), rs[ring] * std::sin(theta));
    }
  }
  auto v = [n](int ring, int k) { return ring * n + ((k % n) + n) % n; };
  mesh.triangles.reserve(8 * n);
  for (int k = 0; k < n; ++k) {
    // Bore surface: outward normal of the solid wall points towards the axis.
    mesh.triangles.emplace_back(v(0, k), v(1, k + 1), v(0, k + 1));
    mesh.triangles.emplace_back(v(0, k), v(1, k), v(1, k + 1));
    // Outer surface: normal points away from the axis.
    mesh.triangles.emplace_back(v(2, k), v(2, k + 1), v(3, k + 1));
    mesh.triangles.emplace_back(v(2, k), v(3, k + 1), v(3, k));
    // Mouth rim face at x = 0: normal −x.
    mesh.triangles.emplace_back(v(0, k), v(0, k + 1), v(2, k + 1));
    mesh.triangles.emplace_back(v(0, k), v(2, k + 1), v(2, k));
    // Far end face at x = L: normal +x.
    mesh.triangles.emplace_back(v(1, k), v(3, k + 1), v(1, k + 1));
    mesh.triangles.emplace_back(v(1, k), v(3, k), v(3, k + 1));
  }
  return mesh;
}

}  // namespace hapticsim
