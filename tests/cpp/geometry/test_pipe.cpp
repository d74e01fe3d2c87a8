#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "hapticsim/geometry/pipe.hpp"

namespace hapticsim {
namespace {

void ExpectInvalid(const PipeSceneParams& params, const std::string& field) {
  try {
    PipeScene scene(params);
    FAIL() << "expected std::invalid_argument naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(PipeGeometry, DefaultsAreValidAndDocumented) {
  PipeScene scene;
  EXPECT_DOUBLE_EQ(scene.radial_clearance_m(), 0.005);
  EXPECT_DOUBLE_EQ(scene.outer_surface_radius_m(), 0.070);
  EXPECT_DOUBLE_EQ(scene.inner_hollow_radius_m(), 0.050);
  EXPECT_EQ(scene.outer_planks().count(), 64);
  EXPECT_EQ(scene.inner_planks().count(), 64);
}

TEST(PipeGeometry, RejectsInvalidParameters) {
  PipeSceneParams p;
  p.outer.bore_radius_m = 0.0;
  ExpectInvalid(p, "outer.bore_radius_m");
  p = PipeSceneParams();
  p.outer.wall_thickness_m = -0.01;
  ExpectInvalid(p, "outer.wall_thickness_m");
  p = PipeSceneParams();
  p.inner.length_m = std::nan("");
  ExpectInvalid(p, "inner.length_m");
  p = PipeSceneParams();
  p.inner.outer_radius_m = 0.061;  // does not fit the 0.060 m bore
  ExpectInvalid(p, "inner.outer_radius_m");
  p = PipeSceneParams();
  p.inner.wall_thickness_m = 0.055;  // no hollow left
  ExpectInvalid(p, "inner.wall_thickness_m");
  p = PipeSceneParams();
  p.pad_depth_m = 0.7;  // deeper than the 0.7 m pipe once the thickness is added
  ExpectInvalid(p, "pad_depth_m");
  p = PipeSceneParams();
  p.inner.length_m = 0.4;  // shorter than the pad depth
  ExpectInvalid(p, "inner.length_m");
  p = PipeSceneParams();
  p.collision_segments = 4;
  ExpectInvalid(p, "collision_segments");
  p = PipeSceneParams();
  p.ray_mesh_segments = 100000;
  ExpectInvalid(p, "ray_mesh_segments");
  p = PipeSceneParams();
  p.pad_thickness_m = 0.0;
  ExpectInvalid(p, "pad_thickness_m");
}

TEST(PipeGeometry, PlanksTileThePolygons) {
  PipeScene scene;
  const TubePlanks& outer = scene.outer_planks();
  const double n = outer.count();
  // Inner face of each outer plank at the bore radius (apothem), outer face at R_o, along its radial axis.
  for (int k = 0; k < outer.count(); ++k) {
    const Eigen::Isometry3d& T = outer.T_pipe_plank[static_cast<size_t>(k)];
    const Eigen::Vector3d radial = T.linear().col(1);
    const double theta = 2.0 * M_PI * k / n;
    EXPECT_NEAR(radial.y(), std::cos(theta), 1e-12);
    EXPECT_NEAR(radial.z(), std::sin(theta), 1e-12);
    const double centre_r = T.translation().dot(radial);
    EXPECT_NEAR(centre_r - outer.half_extents_m[1], 0.060, 1e-12);
    EXPECT_NEAR(centre_r + outer.half_extents_m[1], 0.070, 1e-12);
    EXPECT_NEAR(T.translation().x(), 0.35, 1e-12);
    EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  }
  // Outer faces meet at the polygon's vertices: tangential half width = R_o tan(pi/N).
  EXPECT_NEAR(outer.half_extents_m[2], 0.070 * std::tan(M_PI / n), 1e-15);
  const TubePlanks& inner = scene.inner_planks();
  EXPECT_NEAR(inner.T_pipe_plank[0].translation().x(), -0.40, 1e-12);
  EXPECT_NEAR(inner.T_pipe_plank[0].translation().y() + inner.half_extents_m[1], 0.055, 1e-12);
}

TEST(PipeGeometry, OuterMeshIsClosedAndOutwardOriented) {
  PipeScene scene;
  const TriangleMesh mesh = scene.OuterPipeMesh();
  const int n = scene.params().ray_mesh_segments;
  EXPECT_EQ(static_cast<int>(mesh.vertices_m.size()), 4 * n);
  EXPECT_EQ(static_cast<int>(mesh.triangles.size()), 8 * n);
  // Signed volume (divergence theorem) equals the wall's volume, positive when outward oriented;
  // the inscribed polygons make it slightly smaller than the exact annulus.
  double volume = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    volume += mesh.vertices_m[t[0]].dot(mesh.vertices_m[t[1]].cross(mesh.vertices_m[t[2]])) / 6.0;
  }
  const double exact = M_PI * (0.070 * 0.070 - 0.060 * 0.060) * 0.70;
  const double polygon = 0.5 * n * std::sin(2.0 * M_PI / n) * (0.070 * 0.070 - 0.060 * 0.060) * 0.70;
  EXPECT_NEAR(volume, polygon, 1e-12);
  EXPECT_LT(volume, exact);
}

}  // namespace
}  // namespace hapticsim
