// Bindings for hapticsim/dynamics/haptic_step.hpp: the full contact-force step of the haptic loop.
#include <pybind11/stl.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/dynamics/handle_dynamics.hpp"
#include "hapticsim/dynamics/haptic_step.hpp"

namespace hapticsim::bindings {

namespace {

py::dict TickDict(const HandleTickOutput& o) {
  py::dict d;
  d["in_collision"] = o.in_collision;
  d["delta_mov"] = o.delta_mov;
  d["pad_contact"] = o.pad_contact;
  d["depth_m"] = o.depth_m;
  d["contact_point_world_m"] = FromVector3(o.contact_point_world_m);
  d["detection_normal_world"] = FromVector3(o.detection_normal_world);
  d["contact_force_n"] = FromVector3(o.contact_force_n);
  return d;
}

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

}  // namespace

void BindDynamics(py::module_& m) {
  // ---- handle dynamics -------------------------------------------------------------------------
  py::class_<HandleDynamicsParams>(m, "HandleDynamicsParams",
                                   "Handle (inner pipe carrier) dynamics: apparent mass, damping, haptic tick, "
                                   "Eq. 1 contact impedance (proxy anchor) and contact request.")
      .def(py::init<>())
      .def_readwrite("mass_kg", &HandleDynamicsParams::mass_kg, "apparent mass m_h (kg), > 0")
      .def_readwrite("damping_n_s_per_m", &HandleDynamicsParams::damping_n_s_per_m, "viscous damping b_h, >= 0")
      .def_readwrite("dt_s", &HandleDynamicsParams::dt_s, "haptic tick (s), > 0")
      .def_readwrite("contact", &HandleDynamicsParams::contact, "Eq. 1 impedance of the contact (ImpedanceParams)")
      .def_readwrite("request", &HandleDynamicsParams::request, "contact query options (ContactRequest)")
      .def("validate", &HandleDynamicsParams::Validate, "Raise ValueError naming the first bad field.");

  py::class_<HandleState>(m, "HandleState", "Mutable handle state: tip position, velocity, impedance state.")
      .def(py::init<>())
      .def_property(
          "position_m", [](const HandleState& s) { return FromVector3(s.position_m); },
          [](HandleState& s, const py::handle& v) { s.position_m = ToVector3(v, "position_m"); },
          "inner pipe tip centre, world (3,), m")
      .def_property(
          "velocity_m_per_s", [](const HandleState& s) { return FromVector3(s.velocity_m_per_s); },
          [](HandleState& s, const py::handle& v) { s.velocity_m_per_s = ToVector3(v, "velocity_m_per_s"); },
          "handle velocity, world (3,), m/s")
      .def_readonly("impedance", &HandleState::impedance, "Eq. 1/2 impedance state (read-only)")
      .def(
          "T_world_inner", [](const HandleState& s) { return FromPose(s.T_world_inner()); },
          "The inner pipe's pose (4, 4): a pure translation to position_m.")
      .def("copy", [](const HandleState& s) { return HandleState(s); }, "An independent copy.");

  py::class_<HandleDynamics>(m, "HandleDynamics",
                             "Translating handle driven by a commanded force plus the Eq. 1 contact force "
                             "(semi-implicit Euler at dt_s).")
      .def(py::init<const PipeScene&, const HandleDynamicsParams&>(), py::arg("scene"),
           py::arg_v("params", HandleDynamicsParams(), "HandleDynamicsParams()"))
      .def_property_readonly("params", &HandleDynamics::params)
      .def(
          "tick",
          [](const HandleDynamics& d, HandleState& state, const py::handle& T_world_outer,
             const py::handle& applied_force_n) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Vector3d force = ToVector3(applied_force_n, "applied_force_n");
            HandleTickOutput out;
            {
              py::gil_scoped_release release;
              d.Tick(state, outer, force, &out);
            }
            return TickDict(out);
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("applied_force_n"),
          "Advance `state` one tick under applied_force_n (3,) N; returns a dict: in_collision, delta_mov, "
          "pad_contact, depth_m, contact_point_world_m, detection_normal_world, contact_force_n.");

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
}

}  // namespace hapticsim::bindings
