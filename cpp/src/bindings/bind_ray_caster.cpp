// Bindings for hapticsim/collision/ray_caster.hpp: the Bullet ray caster, the Eq. 4–6 normal estimator
// and the 64-ray visual sensor. Conversion, argument names, shape checks, GIL release and documentation
// only: every check of values (rigid poses, finite points, non-zero directions, parameter ranges) is the
// core's, raised as ValueError.
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/collision/ray_caster.hpp"

namespace hapticsim::bindings {

void BindRayCaster(py::module_& m) {
  m.attr("VISUAL_RAYS") = kVisualRays;
  m.attr("VISUAL_RINGS") = kVisualRings;
  m.attr("VISUAL_AZIMUTHS") = kVisualAzimuths;
  m.attr("MAX_NORMAL_RAYS") = kMaxNormalRays;

  py::enum_<RayHitType>(m, "RayHitType",
                        "What a ray hit; the value is the one-hot column of the visual observation.")
      .value("OUTER_PIPE", RayHitType::kOuterPipe)
      .value("PAD", RayHitType::kPad)
      .value("NOTHING", RayHitType::kNothing);

  py::class_<RayHit>(m, "RayHit", "Closest hit of one ray (world frame).")
      .def_property_readonly("type", [](const RayHit& h) { return h.type; })
      .def_property_readonly("distance_m", [](const RayHit& h) { return h.distance_m; },
                             "Distance from the origin (m); max_range_m when nothing was hit.")
      .def_property_readonly("point_m", [](const RayHit& h) { return FromVector3(h.point_world_m); },
                             "(3,) origin + distance * unit direction (m).")
      .def_property_readonly("normal", [](const RayHit& h) { return FromVector3(h.normal_world); },
                             "(3,) outward unit normal of the solid hit; zeros when nothing was hit.")
      .def("__repr__", [](const RayHit& h) {
        return "RayHit(type=" + std::to_string(static_cast<int>(h.type)) +
               ", distance_m=" + std::to_string(h.distance_m) + ")";
      });

  py::class_<NormalEstimatorParams>(m, "NormalEstimatorParams",
                                    "Ray-cast surface-normal estimator (paper Sec. 3.4.2, Eq. 4-6).")
      .def(py::init<>())
      .def_readwrite("num_rays", &NormalEstimatorParams::num_rays, "n_ray, in [3, MAX_NORMAL_RAYS]; default 8.")
      .def_readwrite("cone_half_angle_deg", &NormalEstimatorParams::cone_half_angle_deg,
                     "Largest angle between a ray and the approach direction (deg), in (0, 45); default 40.")
      .def_readwrite("standoff_m", &NormalEstimatorParams::standoff_m,
                     "Ray origin = contact point - standoff_m * approach (m), > 0; default 0.004.")
      .def_readwrite("ray_length_m", &NormalEstimatorParams::ray_length_m,
                     "Ray length from the origin (m), > standoff_m; default 0.012.")
      .def_readwrite("max_hit_normal_angle_deg", &NormalEstimatorParams::max_hit_normal_angle_deg,
                     "Reject hits whose normal is further than this from the reversed ray (deg), in (0, 90]; "
                     "default 60.")
      .def("validate", &NormalEstimatorParams::Validate, "Raise ValueError naming the first invalid field.");

  py::class_<NormalEstimate>(m, "NormalEstimate", "Result of RayCaster.estimate_normal (world frame).")
      .def_property_readonly("normal", [](const NormalEstimate& e) { return FromVector3(e.normal); },
                             "(3,) unit normal out of the outer pipe's surface (normal . approach < 0).")
      .def_property_readonly("centroid_m", [](const NormalEstimate& e) { return FromVector3(e.centroid_m); },
                             "(3,) Eq. 4 centroid of the valid hits (m); the contact point on fallback.")
      .def_property_readonly("num_hits", [](const NormalEstimate& e) { return e.num_hits; })
      .def_property_readonly("used_fallback", [](const NormalEstimate& e) { return e.used_fallback; },
                             "True when fewer than 3 usable hits: normal = -approach.")
      .def("__repr__", [](const NormalEstimate& e) {
        return "NormalEstimate(num_hits=" + std::to_string(e.num_hits) +
               ", used_fallback=" + (e.used_fallback ? std::string("True") : std::string("False")) + ")";
      });

  py::class_<VisualSensorParams>(m, "VisualSensorParams",
                                 "64-ray visual sensor on the inner pipe's axis (paper Sec. 3.4.2, Fig. 5b).")
      .def(py::init<>())
      .def_readwrite("mount_offset_m", &VisualSensorParams::mount_offset_m,
                     "Sensor behind the tip along -x of frame I (m), >= 0; default 0.")
      .def_readwrite("max_polar_angle_deg", &VisualSensorParams::max_polar_angle_deg,
                     "Outer edge of the 4 ring bands (deg), in (0, 90); rings at (2j+1)/8 of it; default 30.")
      .def_readwrite("max_range_m", &VisualSensorParams::max_range_m, "Ray length (m), > 0; default 1.5.")
      .def("validate", &VisualSensorParams::Validate, "Raise ValueError naming the first invalid field.");

  py::class_<RayCaster>(m, "RayCaster",
                        "Immutable Bullet ray scene of the outer pipe and the success pad, in frame O. Built once "
                        "from a PipeScene (no reference to it is kept); every query takes the poses, so one "
                        "RayCaster serves many environments. Queries release the GIL and are thread-safe.")
      .def(py::init<const PipeScene&>(), py::arg("scene"))
      .def_property_readonly("num_triangles", &RayCaster::num_triangles)
      .def(
          "cast_ray",
          [](const RayCaster& rc, const py::object& T_world_outer, const py::object& origin_m,
             const py::object& direction, double max_range_m) {
            const Eigen::Isometry3d T = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Vector3d origin = ToVector3(origin_m, "origin_m");
            const Eigen::Vector3d dir = ToVector3(direction, "direction");
            py::gil_scoped_release release;
            return rc.CastRay(T, origin, dir, max_range_m);
          },
          py::arg("T_world_outer"), py::arg("origin_m"), py::arg("direction"), py::arg("max_range_m") = 1.5,
          "Closest hit on the outer pipe or the pad along origin_m + t * direction, t in [0, max_range_m]. "
          "T_world_outer: (4, 4) pose of frame O; origin_m, direction: (3,) world frame (direction non-zero, "
          "normalised here).")
      .def(
          "estimate_normal",
          [](const RayCaster& rc, const py::object& T_world_outer, const py::object& contact_point_m,
             const py::object& approach_direction, const NormalEstimatorParams& params) {
            const Eigen::Isometry3d T = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Vector3d contact = ToVector3(contact_point_m, "contact_point_m");
            const Eigen::Vector3d approach = ToVector3(approach_direction, "approach_direction");
            py::gil_scoped_release release;
            return rc.EstimateNormal(T, contact, approach, params);
          },
          py::arg("T_world_outer"), py::arg("contact_point_m"), py::arg("approach_direction"),
          py::arg_v("params", NormalEstimatorParams(), "NormalEstimatorParams()"),
          "Eq. 4-6 surface normal of the outer pipe at a contact point. approach_direction: (3,) from the inner "
          "pipe into the outer pipe's surface (minus the FCL contact normal). Returns a NormalEstimate whose "
          "normal points out of the outer pipe, towards the inner pipe.")
      .def(
          "sense_visual",
          [](const RayCaster& rc, const py::object& T_world_outer, const py::object& T_world_inner,
             const VisualSensorParams& params) {
            const Eigen::Isometry3d To = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Isometry3d Ti = ToPose(T_world_inner, "T_world_inner");
            py::array_t<double> out({static_cast<py::ssize_t>(kVisualRays), py::ssize_t{4}});
            Eigen::Map<VisualObservation> view(out.mutable_data());
            {
              py::gil_scoped_release release;
              rc.SenseVisual(To, Ti, params, view);
            }
            return out;
          },
          py::arg("T_world_outer"), py::arg("T_world_inner"), py::arg_v("params", VisualSensorParams(), "VisualSensorParams()"),
          "(64, 4) float64 visual observation. Row 16*j + k: ring j = 0..3 (innermost first) at polar angle "
          "max_polar_angle_deg*(2j+1)/8 about +x of frame I, azimuth 2*pi*k/16 from +y towards +z, from the "
          "sensor at (-mount_offset_m, 0, 0) in frame I. Columns: one-hot [outer pipe, pad, nothing], then the "
          "hit distance in metres (max_range_m when nothing is hit).")
      .def_static(
          "visual_ray_directions",
          [](const VisualSensorParams& params) {
            const auto dirs = RayCaster::VisualRayDirections(params);
            py::array_t<double> out({static_cast<py::ssize_t>(kVisualRays), py::ssize_t{3}});
            Eigen::Map<Eigen::Matrix<double, kVisualRays, 3, Eigen::RowMajor>>(out.mutable_data()) = dirs;
            return out;
          },
          py::arg_v("params", VisualSensorParams(), "VisualSensorParams()"),
          "(64, 3) unit ray directions of sense_visual in frame I, in row order.");
}

}  // namespace hapticsim::bindings
