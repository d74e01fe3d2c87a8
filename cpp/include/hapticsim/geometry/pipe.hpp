// Pipe geometry of the insertion task (paper Sec. 4): the fixed outer pipe with the success pad
// inside it, and the inner pipe carried by the handle. Immutable model: built once from validated
// parameters, shared read-only by the contact query, the ray caster and every environment.
//
// Frames (right-handed, metres):
//   O  outer-pipe frame: axis along +x, the mouth (entry rim face) in the plane x = 0, the bore
//      open towards +x up to x = outer.length_m where the far end face closes the wall.
//   I  inner-pipe frame: axis along +x, the tip (the end that enters the outer pipe) in the plane
//      x = 0, the body extending towards −x to x = −inner.length_m (where the handle holds it).
// The task translates I only, but every query takes full rigid transforms T_world_O and T_world_I.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace hapticsim {

struct OuterPipeParams {
  double bore_radius_m = 0.060;     // inner (bore) radius R_b: a 120 mm bore
  double wall_thickness_m = 0.010;  // so the outer surface radius is R_o = 0.070 m
  double length_m = 0.70;           // must exceed the pad depth plus the pad's thickness
};

struct InnerPipeParams {
  double outer_radius_m = 0.055;    // a_o: 5 mm radial clearance in the default 60 mm bore
  double wall_thickness_m = 0.005;  // so the hollow has radius a_i = 0.050 m
  double length_m = 0.80;           // must exceed the pad depth (the handle stays outside)
};

struct PipeSceneParams {
  OuterPipeParams outer;
  InnerPipeParams inner;
  double pad_depth_m = 0.5;        // success pad: its front face at x = pad_depth_m in frame O
  double pad_thickness_m = 0.002;  // pad occupies x in [pad_depth_m, pad_depth_m + thickness]
  int collision_segments = 64;     // planks per pipe in the FCL convex decomposition
  int ray_mesh_segments = 128;     // facets around the circumference of the Bullet ray mesh

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

// A tube wall decomposed into `count` identical box planks (a convex decomposition of the concave
// pipe). Plank k is centred at angle θ_k = 2πk/count around the pipe axis; its box axes are
// x = pipe axis, y = radial (outwards, (0, cos θ_k, sin θ_k)), z = tangential. The inner faces of
// the planks tile a regular polygon whose apothem is the tube's inner radius and the outer faces a
// polygon whose apothem is its outer radius, so a flat face touches each true cylinder along a line.
struct TubePlanks {
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Zero();  // (axial, radial, tangential)
  std::vector<Eigen::Isometry3d> T_pipe_plank;               // box centre pose in the pipe frame
  double inner_apothem_m = 0.0;
  double outer_apothem_m = 0.0;
  int count() const { return static_cast<int>(T_pipe_plank.size()); }
};

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices_m;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside the solid
};

class PipeScene {
 public:
  explicit PipeScene(const PipeSceneParams& params = PipeSceneParams());

  const PipeSceneParams& params() const { return params_; }
  const TubePlanks& outer_planks() const { return outer_planks_; }  // in frame O
  const TubePlanks& inner_planks() const { return inner_planks_; }  // in frame I

  // Closed surface of the outer pipe's wall in frame O (bore, outer surface, mouth rim face,
  // far end face), ray_mesh_segments facets around, vertices on the true circles.
  TriangleMesh OuterPipeMesh() const;

  double outer_bore_radius_m() const { return params_.outer.bore_radius_m; }
  double outer_surface_radius_m() const { return params_.outer.bore_radius_m + params_.outer.wall_thickness_m; }
  double inner_outer_radius_m() const { return params_.inner.outer_radius_m; }
  double inner_hollow_radius_m() const { return params_.inner.outer_radius_m - params_.inner.wall_thickness_m; }
  double radial_clearance_m() const { return params_.outer.bore_radius_m - params_.inner.outer_radius_m; }

 private:
  PipeSceneParams params_;
  TubePlanks outer_planks_;
  TubePlanks inner_planks_;
};

}  // namespace hapticsim
