// Bindings for hapticsim/task/haptic_step.hpp: the full contact-force step of the haptic loop.
#include <pybind11/stl.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/task/haptic_step.hpp"
#include "hapticsim/task/visual_trajectory.hpp"

namespace hapticsim::bindings {

namespace {

py::dict OutputDict(const HapticStepOutput& o) {
  py::dict d;
  d["in_collision"] = o.in_collision;
  d["delta_mov"] = o.delta_mov;
  d["onset"] = o.onset;
  d["pad_contact"] = o.pad_contact;
  d["num_contacts"] = o.num_contacts;
  d["depth_m"] = o.depth_m;
  d["contact_point_world_m"] = FromVector3(o.contact_point_world_m);
  d["contact_normal_world"] = FromVector3(o.contact_normal_world);
  d["detection_normal_world"] = FromVector3(o.detection_normal_world);
  d["normal_fallback"] = o.normal_fallback;
  d["velocity_m_per_s"] = FromVector3(o.velocity_m_per_s);
  d["impulse_magnitude_n"] = o.impulse_magnitude_n;
  d["impulse_n"] = FromVector3(o.impulse_n);
  d["contact_force_n"] = FromVector3(o.contact_force_n);
  d["normal_force_n"] = FromVector3(o.normal_force_n);
  d["friction_force_n"] = FromVector3(o.friction_force_n);
  d["rendered_force_n"] = FromVector3(o.rendered_force_n);
  return d;
}

// Stacks one field of every output into an (N,) or (N, 3) array.
template <typename Get>
py::array_t<double> StackVectors(const std::vector<HapticStepOutput>& outs, Get get) {
  py::array_t<double> a({static_cast<py::ssize_t>(outs.size()), py::ssize_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (size_t i = 0; i < outs.size(); ++i) {
    const Eigen::Vector3d v = get(outs[i]);
    for (int j = 0; j < 3; ++j) w(static_cast<py::ssize_t>(i), j) = v[j];
  }
  return a;
}

template <typename T, typename Get>
py::array_t<T> StackScalars(const std::vector<HapticStepOutput>& outs, Get get) {
  py::array_t<T> a(static_cast<py::ssize_t>(outs.size()));
  auto w = a.template mutable_unchecked<1>();
  for (size_t i = 0; i < outs.size(); ++i) w(static_cast<py::ssize_t>(i)) = static_cast<T>(get(outs[i]));
  return a;
}

std::vector<Eigen::Isometry3d> ToPoses(const py::handle& obj, const char* name) {
  const DoubleArray poses = AsArray(obj, name, {-1, 4, 4});
  std::vector<Eigen::Isometry3d> path(static_cast<size_t>(poses.shape(0)));
  auto r = poses.unchecked<3>();
  for (size_t i = 0; i < path.size(); ++i) {
    Eigen::Matrix4d mat;
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) mat(a, b) = r(static_cast<py::ssize_t>(i), a, b);
    }
    path[i].matrix() = mat;
  }
  return path;
}

py::array_t<std::int64_t> ToArray(const std::vector<std::int64_t>& ns) {
  py::array_t<std::int64_t> a(static_cast<py::ssize_t>(ns.size()));
  auto w = a.mutable_unchecked<1>();
  for (size_t i = 0; i < ns.size(); ++i) w(static_cast<py::ssize_t>(i)) = ns[i];
  return a;
}

}  // namespace

void BindTask(py::module_& m) {
  py::class_<HapticStepParams>(m, "HapticStepParams", "Haptic tick, contact request, estimator, Eq. 1-9 parameters.")
      .def(py::init<>())
      .def_readwrite("dt_s", &HapticStepParams::dt_s)
      .def_readwrite("contact", &HapticStepParams::contact)
      .def_readwrite("normal_estimator", &HapticStepParams::normal_estimator)
      .def_readwrite("contact_force", &HapticStepParams::contact_force)
      .def_readwrite("impedance", &HapticStepParams::impedance)
      .def("validate", &HapticStepParams::Validate);

  py::class_<HapticStepState>(m, "HapticStepState", "Per-episode state of the haptic step (anchor latch, x^{t-1}).")
      .def(py::init<>())
      .def_readonly("impedance", &HapticStepState::impedance)
      .def_readonly("has_previous", &HapticStepState::has_previous)
      .def_property_readonly("previous_position_m",
                             [](const HapticStepState& s) { return FromVector3(s.previous_position_m); })
      .def_readonly("previous_in_collision", &HapticStepState::previous_in_collision)
      .def("reset", &HapticStepState::Reset);

  py::class_<HapticStep>(m, "HapticStep",
                         "One full contact-force step: FCL contacts, ray-cast normal (Eq. 4-6), Eq. 1-3, 7-9.")
      .def(py::init<const PipeScene&, const HapticStepParams&>(), py::arg("scene"),
           py::arg_v("params", HapticStepParams(), "HapticStepParams()"))
      .def_property_readonly("params", &HapticStep::params)
      .def_property_readonly("contact_query", &HapticStep::contact_query, py::return_value_policy::reference_internal)
      .def_property_readonly("ray_caster", &HapticStep::ray_caster, py::return_value_policy::reference_internal)
      .def(
          "step",
          [](const HapticStep& s, HapticStepState& state, const py::handle& T_world_outer,
             const py::handle& T_world_inner) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Isometry3d inner = ToPose(T_world_inner, "T_world_inner");
            HapticStepOutput out;
            {
              py::gil_scoped_release release;
              s.Step(state, outer, inner, &out);
            }
            return OutputDict(out);
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("T_world_inner"),
          "Advance one haptic tick with the inner pipe at T_world_inner; returns a dict of the outputs.")
      .def(
          "run",
          [](const HapticStep& s, HapticStepState& state, const py::handle& T_world_outer,
             const py::handle& T_world_inner) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const std::vector<Eigen::Isometry3d> path = ToPoses(T_world_inner, "T_world_inner");
            std::vector<HapticStepOutput> outs;
            std::vector<std::int64_t> ns;
            {
              py::gil_scoped_release release;
              s.Run(state, outer, path, &outs, &ns);
            }
            py::dict d;
            d["in_collision"] = StackScalars<bool>(outs, [](const HapticStepOutput& o) { return o.in_collision; });
            d["delta_mov"] = StackScalars<std::int32_t>(outs, [](const HapticStepOutput& o) { return o.delta_mov; });
            d["onset"] = StackScalars<bool>(outs, [](const HapticStepOutput& o) { return o.onset; });
            d["pad_contact"] = StackScalars<bool>(outs, [](const HapticStepOutput& o) { return o.pad_contact; });
            d["num_contacts"] =
                StackScalars<std::int32_t>(outs, [](const HapticStepOutput& o) { return o.num_contacts; });
            d["depth_m"] = StackScalars<double>(outs, [](const HapticStepOutput& o) { return o.depth_m; });
            d["normal_fallback"] =
                StackScalars<bool>(outs, [](const HapticStepOutput& o) { return o.normal_fallback; });
            d["impulse_magnitude_n"] =
                StackScalars<double>(outs, [](const HapticStepOutput& o) { return o.impulse_magnitude_n; });
            d["contact_point_world_m"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.contact_point_world_m; });
            d["contact_normal_world"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.contact_normal_world; });
            d["detection_normal_world"] =
                StackVectors(outs, [](const HapticStepOutput& o) { return o.detection_normal_world; });
            d["velocity_m_per_s"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.velocity_m_per_s; });
            d["impulse_n"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.impulse_n; });
            d["contact_force_n"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.contact_force_n; });
            d["normal_force_n"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.normal_force_n; });
            d["friction_force_n"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.friction_force_n; });
            d["rendered_force_n"] = StackVectors(outs, [](const HapticStepOutput& o) { return o.rendered_force_n; });
            d["step_ns"] = ToArray(ns);
            return d;
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("T_world_inner"),
          "Run one tick per pose of T_world_inner (N, 4, 4); returns a dict of stacked arrays, including "
          "step_ns, the C++ wall-clock nanoseconds of every tick.");

  m.def(
      "run_visual",
      [](const RayCaster& rays, const py::handle& T_world_outer, const py::handle& T_world_inner,
         const VisualSensorParams& params) {
        const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
        const std::vector<Eigen::Isometry3d> path = ToPoses(T_world_inner, "T_world_inner");
        std::vector<VisualObservation> obs;
        std::vector<std::int64_t> ns;
        {
          py::gil_scoped_release release;
          RunVisual(rays, outer, path, params, &obs, &ns);
        }
        py::array_t<double> out({static_cast<py::ssize_t>(obs.size()), py::ssize_t{kVisualRays}, py::ssize_t{4}});
        auto w = out.mutable_unchecked<3>();
        for (size_t i = 0; i < obs.size(); ++i) {
          for (int r = 0; r < kVisualRays; ++r) {
            for (int c = 0; c < 4; ++c) w(static_cast<py::ssize_t>(i), r, c) = obs[i](r, c);
          }
        }
        return py::make_tuple(out, ToArray(ns));
      },
      py::arg("ray_caster"), py::arg("T_world_outer"), py::arg("T_world_inner"),
      py::arg_v("params", VisualSensorParams(), "VisualSensorParams()"),
      "Visual observations (N, 64, 4) along T_world_inner (N, 4, 4), and the C++ nanoseconds of each.");
}

}  // namespace hapticsim::bindings
