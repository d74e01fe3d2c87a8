// Test oracle: exact contact model of two tubes with parallel axes (test code only).
#pragma once

#include <algorithm>
#include <cmath>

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

}  // namespace hapticsim::testing
