// Bindings for hapticsim/dynamics/: the handle dynamics, the full contact-force step of the haptic
// loop and the 6-DOF pipe (rigid body, RCC grip, multi-point contact wrench; with the contact-feature
// options it uses from collision/), with their results as read-only classes (results.hpp). Conversion and shape checks
// only; the GIL is released around every physics call, so a state object must be used by one caller at a time.
#include <pybind11/stl.h>

#include <cstdint>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/dynamics/handle_dynamics.hpp"
#include "hapticsim/dynamics/haptic_step.hpp"
#include "hapticsim/dynamics/pipe_body_6dof.hpp"
#include "hapticsim/dynamics/rigid_body.hpp"
#include "pickle.hpp"
#include "results.hpp"

namespace hapticsim::bindings {

// HapticStep.run's result: one row per tick, and the C++ wall-clock nanoseconds of each tick.
struct HapticStepTrace : Rows<HapticStepOutput> {
  py::array_t<std::int64_t> step_ns;
};

// PipeBody6Dof.run's result: the same for the 6-DOF pipe.
struct PipeBody6DofTrace : Rows<PipeStep6DofOutput> {
  py::array_t<std::int64_t> step_ns;
};

// The 6-DOF pipe: parameters, command, state, model (pipe_body_6dof.hpp and the headers it builds on).
void BindPipeBody6Dof(py::module_& m) {
  py::class_<MassProperties>(m, "MassProperties", "Mass and principal moments of inertia about the centre of mass.")
      .def(py::init<>())
      .def_readwrite("mass_kg", &MassProperties::mass_kg, "mass (kg), > 0")
      .def_property(
          "principal_inertia_kg_m2", [](const MassProperties& p) { return FromVector3(p.principal_inertia_kg_m2); },
          [](MassProperties& p, const ArrayLike& v) {
            p.principal_inertia_kg_m2 = ToVector3(v, "principal_inertia_kg_m2");
          },
          "(I_xx, I_yy, I_zz) in the body frame (3,), kg·m²")
      .def("validate", &MassProperties::Validate, "Raise ValueError naming the first bad field.");
  m.def("tube_mass_properties", &TubeMassProperties, py::arg("outer_radius_m"), py::arg("inner_radius_m"),
        py::arg("length_m"), py::arg("density_kg_per_m3"),
        "Mass properties of a thick-walled tube (axis x) of uniform density (closed form).");

  py::class_<RigidBodyState>(m, "RigidBodyState",
                             "A rigid body's state, world frame: centre of mass, orientation, velocities.")
      .def(py::init<>())
      .def_property(
          "position_m", [](const RigidBodyState& s) { return FromVector3(s.position_m); },
          [](RigidBodyState& s, const ArrayLike& v) { s.position_m = ToVector3(v, "position_m"); },
          "centre of mass (3,), m")
      .def_property(
          "orientation_wxyz",
          [](const RigidBodyState& s) {
            py::array_t<double> a(4);
            auto w = a.mutable_unchecked<1>();
            w(0) = s.orientation.w();
            w(1) = s.orientation.x();
            w(2) = s.orientation.y();
            w(3) = s.orientation.z();
            return a;
          },
          [](RigidBodyState& s, const ArrayLike& v) {
            const DoubleArray a = AsArray(v, "orientation_wxyz", {4});
            s.orientation = Eigen::Quaterniond(a.at(0), a.at(1), a.at(2), a.at(3));
          },
          "unit quaternion (w, x, y, z) of R_world_body (4,)")
      .def_property(
          "velocity_m_per_s", [](const RigidBodyState& s) { return FromVector3(s.velocity_m_per_s); },
          [](RigidBodyState& s, const ArrayLike& v) { s.velocity_m_per_s = ToVector3(v, "velocity_m_per_s"); },
          "centre-of-mass velocity (3,), m/s")
      .def_property(
          "angular_velocity_rad_per_s",
          [](const RigidBodyState& s) { return FromVector3(s.angular_velocity_rad_per_s); },
          [](RigidBodyState& s, const ArrayLike& v) {
            s.angular_velocity_rad_per_s = ToVector3(v, "angular_velocity_rad_per_s");
          },
          "angular velocity, world (3,), rad/s")
      .def(
          "T_world_body", [](const RigidBodyState& s) { return FromPose(s.T_world_body()); },
          "The body's pose (4, 4).");

  py::class_<GripComplianceParams>(m, "GripComplianceParams",
                                   "Remote-centre compliance between handle and pipe (grip_compliance.hpp): stiffness "
                                   "and damping diagonal in the handle's frame, centre on the pipe axis.")
      .def(py::init<>())
      .def_readwrite("compliance_centre_x_m", &GripComplianceParams::compliance_centre_x_m,
                     "station of the compliance centre on frame I's axis (tip 0, back -length), m")
      .def_readwrite("axial_stiffness_n_per_m", &GripComplianceParams::axial_stiffness_n_per_m)
      .def_readwrite("lateral_stiffness_n_per_m", &GripComplianceParams::lateral_stiffness_n_per_m)
      .def_readwrite("torsional_stiffness_n_m_per_rad", &GripComplianceParams::torsional_stiffness_n_m_per_rad)
      .def_readwrite("bending_stiffness_n_m_per_rad", &GripComplianceParams::bending_stiffness_n_m_per_rad)
      .def_readwrite("axial_damping_n_s_per_m", &GripComplianceParams::axial_damping_n_s_per_m)
      .def_readwrite("lateral_damping_n_s_per_m", &GripComplianceParams::lateral_damping_n_s_per_m)
      .def_readwrite("torsional_damping_n_m_s_per_rad", &GripComplianceParams::torsional_damping_n_m_s_per_rad)
      .def_readwrite("bending_damping_n_m_s_per_rad", &GripComplianceParams::bending_damping_n_m_s_per_rad)
      .def("validate", &GripComplianceParams::Validate, "Raise ValueError naming the first bad field.")
      .def(FieldPickle("GripComplianceParams", &GripComplianceParams::compliance_centre_x_m,
                       &GripComplianceParams::axial_stiffness_n_per_m, &GripComplianceParams::lateral_stiffness_n_per_m,
                       &GripComplianceParams::torsional_stiffness_n_m_per_rad,
                       &GripComplianceParams::bending_stiffness_n_m_per_rad,
                       &GripComplianceParams::axial_damping_n_s_per_m, &GripComplianceParams::lateral_damping_n_s_per_m,
                       &GripComplianceParams::torsional_damping_n_m_s_per_rad,
                       &GripComplianceParams::bending_damping_n_m_s_per_rad));

  py::class_<ContactFeatureParams>(m, "ContactFeatureParams",
                                   "Grouping of plank-pair contacts into one contact per touching feature "
                                   "(collision/contact_features.hpp).")
      .def(py::init<>())
      .def_readwrite("max_features", &ContactFeatureParams::max_features, "deepest features kept, in [1, 64]")
      .def_readwrite("plank_window", &ContactFeatureParams::plank_window, "plank index distance joining two pairs")
      .def_readwrite("merge_angle_rad", &ContactFeatureParams::merge_angle_rad, "normals further apart: two features")
      .def_readwrite("check_pad", &ContactFeatureParams::check_pad)
      .def_readwrite("broad_phase_margin_m", &ContactFeatureParams::broad_phase_margin_m)
      .def("validate", &ContactFeatureParams::Validate, "Raise ValueError naming the first bad field.")
      .def(FieldPickle("ContactFeatureParams", &ContactFeatureParams::max_features, &ContactFeatureParams::plank_window,
                       &ContactFeatureParams::merge_angle_rad, &ContactFeatureParams::check_pad,
                       &ContactFeatureParams::broad_phase_margin_m));

  py::class_<ContactWrenchParams>(m, "ContactWrenchParams",
                                  "Eq. 1 per contact feature with Coulomb friction (contact_wrench.hpp).")
      .def(py::init<>())
      .def_readwrite("impedance", &ContactWrenchParams::impedance, "Eq. 1 per point (ImpedanceParams)")
      .def_readwrite("features", &ContactWrenchParams::features, "ContactFeatureParams (max_features <= 8)")
      .def_readwrite("match_radius_m", &ContactWrenchParams::match_radius_m,
                     "a feature continues a point of the previous tick within this distance across the pipe's axis (m)")
      .def("validate", &ContactWrenchParams::Validate, "Raise ValueError naming the first bad field.")
      .def(FieldPickle("ContactWrenchParams", &ContactWrenchParams::impedance, &ContactWrenchParams::features,
                       &ContactWrenchParams::match_radius_m));

  py::class_<PipeBody6DofParams>(m, "PipeBody6DofParams",
                                 "The 6-DOF inner pipe: tick, pipe mass, grip, contact, handle body, speed bounds.")
      .def(py::init<>())
      .def_readwrite("dt_s", &PipeBody6DofParams::dt_s, "tick (s), > 0")
      .def_readwrite("pipe_density_kg_per_m3", &PipeBody6DofParams::pipe_density_kg_per_m3)
      .def_readwrite("pipe_mass_kg", &PipeBody6DofParams::pipe_mass_kg, "> 0 overrides the density; 0: from it")
      .def_property(
          "gravity_m_per_s2", [](const PipeBody6DofParams& p) { return FromVector3(p.gravity_m_per_s2); },
          [](PipeBody6DofParams& p, const ArrayLike& v) { p.gravity_m_per_s2 = ToVector3(v, "gravity_m_per_s2"); },
          "uniform field on the pipe, world (3,), m/s² (zero: the handle compensates gravity)")
      .def_readwrite("grip", &PipeBody6DofParams::grip, "GripComplianceParams")
      .def_readwrite("contact", &PipeBody6DofParams::contact, "ContactWrenchParams")
      .def_readwrite("handle_mass_kg", &PipeBody6DofParams::handle_mass_kg)
      .def_readwrite("handle_inertia_kg_m2", &PipeBody6DofParams::handle_inertia_kg_m2)
      .def_readwrite("handle_damping_n_s_per_m", &PipeBody6DofParams::handle_damping_n_s_per_m)
      .def_readwrite("handle_angular_damping_n_m_s_per_rad", &PipeBody6DofParams::handle_angular_damping_n_m_s_per_rad)
      .def_readwrite("max_point_speed_m_per_s", &PipeBody6DofParams::max_point_speed_m_per_s)
      .def_readwrite("max_rotation_per_step_rad", &PipeBody6DofParams::max_rotation_per_step_rad)
      .def("validate", &PipeBody6DofParams::Validate, py::arg("scene"),
           "Raise ValueError naming the bad field(s): ranges, stability and tunnelling bounds for the scene's pipe.")
      .def("pipe_mass", &PipeBody6DofParams::PipeMass, py::arg("scene"), "The pipe's MassProperties.")
      .def(FieldPickle("PipeBody6DofParams", &PipeBody6DofParams::dt_s, &PipeBody6DofParams::pipe_density_kg_per_m3,
                       &PipeBody6DofParams::pipe_mass_kg, &PipeBody6DofParams::gravity_m_per_s2,
                       &PipeBody6DofParams::grip, &PipeBody6DofParams::contact, &PipeBody6DofParams::handle_mass_kg,
                       &PipeBody6DofParams::handle_inertia_kg_m2, &PipeBody6DofParams::handle_damping_n_s_per_m,
                       &PipeBody6DofParams::handle_angular_damping_n_m_s_per_rad,
                       &PipeBody6DofParams::max_point_speed_m_per_s, &PipeBody6DofParams::max_rotation_per_step_rad));

  py::enum_<HandleCommandMode>(m, "HandleCommandMode", "How the handle of the 6-DOF pipe is commanded.")
      .value("POSE", HandleCommandMode::kPose, "The handle follows T_world_handle with the given twist.")
      .value("WRENCH", HandleCommandMode::kWrench, "Force and torque on the handle body.");

  py::class_<HandleCommand>(m, "HandleCommand", "One tick's command of the 6-DOF pipe's handle (world frame).")
      .def(py::init<>())
      .def_readwrite("mode", &HandleCommand::mode, "HandleCommandMode.POSE (default) or WRENCH")
      .def_property(
          "T_world_handle", [](const HandleCommand& c) { return FromPose(c.T_world_handle); },
          [](HandleCommand& c, const ArrayLike& v) { c.T_world_handle = ToPose(v, "T_world_handle"); },
          "POSE: the handle pose (frame I's pose with a rigid grip) (4, 4)")
      .def_property(
          "velocity_m_per_s", [](const HandleCommand& c) { return FromVector3(c.velocity_m_per_s); },
          [](HandleCommand& c, const ArrayLike& v) { c.velocity_m_per_s = ToVector3(v, "velocity_m_per_s"); },
          "POSE: velocity of the handle's compliance centre (3,), m/s")
      .def_property(
          "angular_velocity_rad_per_s",
          [](const HandleCommand& c) { return FromVector3(c.angular_velocity_rad_per_s); },
          [](HandleCommand& c, const ArrayLike& v) {
            c.angular_velocity_rad_per_s = ToVector3(v, "angular_velocity_rad_per_s");
          },
          "POSE: the handle's angular velocity (3,), rad/s")
      .def_property(
          "force_n", [](const HandleCommand& c) { return FromVector3(c.force_n); },
          [](HandleCommand& c, const ArrayLike& v) { c.force_n = ToVector3(v, "force_n"); },
          "WRENCH: force on the handle at its compliance centre (3,), N")
      .def_property(
          "torque_n_m", [](const HandleCommand& c) { return FromVector3(c.torque_n_m); },
          [](HandleCommand& c, const ArrayLike& v) { c.torque_n_m = ToVector3(v, "torque_n_m"); },
          "WRENCH: torque on the handle (3,), N·m")
      .def_property(
          "external_force_n", [](const HandleCommand& c) { return FromVector3(c.external_force_n); },
          [](HandleCommand& c, const ArrayLike& v) { c.external_force_n = ToVector3(v, "external_force_n"); },
          "either mode: force straight on the pipe at external_point_inner_m (3,), N")
      .def_property(
          "external_point_inner_m", [](const HandleCommand& c) { return FromVector3(c.external_point_inner_m); },
          [](HandleCommand& c, const ArrayLike& v) {
            c.external_point_inner_m = ToVector3(v, "external_point_inner_m");
          },
          "its point of application in frame I (3,), m")
      .def_property(
          "external_torque_n_m", [](const HandleCommand& c) { return FromVector3(c.external_torque_n_m); },
          [](HandleCommand& c, const ArrayLike& v) { c.external_torque_n_m = ToVector3(v, "external_torque_n_m"); },
          "either mode: torque straight on the pipe (3,), N·m");

  py::class_<PipeBody6DofState>(m, "PipeBody6DofState",
                                "Mutable state of the 6-DOF pipe: the pipe and handle bodies and the contact points. "
                                "Make one with PipeBody6Dof.make_state; one caller at a time.")
      .def_readwrite("pipe", &PipeBody6DofState::pipe, "the pipe's RigidBodyState (centre of mass)")
      .def_readwrite("handle", &PipeBody6DofState::handle, "the handle body's RigidBodyState (WRENCH mode)")
      .def_property_readonly(
          "num_contact_points", [](const PipeBody6DofState& s) { return s.contact.count; },
          "contact points carried to the next tick")
      .def(
          "copy", [](const PipeBody6DofState& s) { return PipeBody6DofState(s); }, "An independent copy.");

  BindResult<ContactPointForce>(m, "ContactPointForce", "One contact point of the 6-DOF pipe (read-only).");
  BindResult<PipeStep6DofOutput>(m, "PipeStep6DofOutput", "One tick of PipeBody6Dof (read-only).")
      .def_property_readonly(
          "T_world_inner", [](const PipeStep6DofOutput& o) { return FromPose(o.T_world_inner); },
          "the pipe's frame I after the tick (4, 4)")
      .def_property_readonly(
          "T_world_handle", [](const PipeStep6DofOutput& o) { return FromPose(o.T_world_handle); },
          "the handle's pose after the tick (4, 4)")
      .def_property_readonly(
          "contacts",
          [](const PipeStep6DofOutput& o) {
            return std::vector<ContactPointForce>(o.contacts.begin(), o.contacts.begin() + o.num_contacts);
          },
          "the contact points of the tick, deepest first (list of ContactPointForce)");

  py::class_<PipeBody6DofTrace> trace6(m, "PipeBody6DofTrace",
                                       "PipeBody6Dof.run's outputs stacked: one row per tick, one read-only numpy "
                                       "array per PipeStep6DofOutput field, and step_ns.");
  DefColumns<PipeBody6DofTrace, PipeStep6DofOutput>(trace6, "(one row per tick)");
  trace6.def_readonly("step_ns", &PipeBody6DofTrace::step_ns, "C++ wall-clock nanoseconds of every tick (N,) int64")
      .def_property_readonly(
          "T_world_inner",
          [](const PipeBody6DofTrace& t) {
            py::array_t<double> a({static_cast<py::ssize_t>(t.rows.size()), py::ssize_t{4}, py::ssize_t{4}});
            auto w = a.mutable_unchecked<3>();
            for (size_t i = 0; i < t.rows.size(); ++i) {
              const Eigen::Matrix4d& mat = t.rows[i].T_world_inner.matrix();
              for (int r = 0; r < 4; ++r) {
                for (int c = 0; c < 4; ++c) w(static_cast<py::ssize_t>(i), r, c) = mat(r, c);
              }
            }
            return a;
          },
          "the pipe's frame I after every tick (N, 4, 4)")
      .def("__repr__",
           [](const PipeBody6DofTrace& t) { return "PipeBody6DofTrace(ticks=" + std::to_string(t.rows.size()) + ")"; });

  py::class_<PipeBody6Dof>(m, "PipeBody6Dof",
                           "The 6-DOF inner pipe: rigid tube, RCC grip to the handle, one Eq. 1 contact point with "
                           "Coulomb friction per feature (pipe_body_6dof.hpp). Immutable; thread-safe per state.")
      .def(py::init<const PipeScene&, const PipeBody6DofParams&>(), py::arg("scene"),
           py::arg_v("params", PipeBody6DofParams(), "PipeBody6DofParams()"))
      .def_property_readonly("params", &PipeBody6Dof::params)
      .def_property_readonly("pipe_mass", &PipeBody6Dof::pipe_mass, "the pipe's MassProperties")
      .def(
          "make_state",
          [](const PipeBody6Dof& b, const ArrayLike& T_world_inner) {
            return b.MakeState(ToPose(T_world_inner, "T_world_inner"));
          },
          py::arg("T_world_inner"), "A state at rest with the pipe at T_world_inner (4, 4) and the grip undeflected.")
      .def(
          "T_world_inner",
          [](const PipeBody6Dof& b, const PipeBody6DofState& s) { return FromPose(b.T_world_inner(s)); },
          py::arg("state"), "The pipe's frame I (4, 4).")
      .def(
          "T_world_handle",
          [](const PipeBody6Dof& b, const PipeBody6DofState& s) { return FromPose(b.T_world_handle(s)); },
          py::arg("state"), "The handle's pose (4, 4).")
      .def(
          "step",
          [](const PipeBody6Dof& b, PipeBody6DofState& state, const ArrayLike& T_world_outer,
             const HandleCommand& command) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            PipeStep6DofOutput out;
            {
              py::gil_scoped_release release;
              b.Step(state, outer, command, &out);
            }
            return out;
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("command"),
          "Advance `state` one tick under `command` (HandleCommand); returns a PipeStep6DofOutput.")
      .def(
          "run",
          [](const PipeBody6Dof& b, PipeBody6DofState& state, const ArrayLike& T_world_outer,
             const std::vector<HandleCommand>& commands) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            PipeBody6DofTrace trace;
            std::vector<std::int64_t> ns;
            {
              py::gil_scoped_release release;
              b.Run(state, outer, commands, &trace.rows, &ns);
            }
            trace.step_ns = ToArray(ns);
            trace.step_ns.attr("flags").attr("writeable") = false;
            return trace;
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("commands"),
          "One tick per HandleCommand of `commands`; returns a PipeBody6DofTrace (one row per tick, with "
          "step_ns, the C++ wall-clock nanoseconds of every tick).");
}

void BindDynamics(py::module_& m) {
  BindResult<HandleTickOutput>(m, "HandleTickOutput", "One tick of HandleDynamics (read-only).");
  BindResult<HapticStepOutput>(m, "HapticStepOutput", "One frame of HapticStep (read-only).");
  py::class_<HapticStepTrace> trace(m, "HapticStepTrace",
                                    "HapticStep.run's outputs stacked: one row per tick, one read-only numpy "
                                    "array per HapticStepOutput field, and step_ns.");
  DefColumns<HapticStepTrace, HapticStepOutput>(trace, "(one row per tick)");
  trace.def_readonly("step_ns", &HapticStepTrace::step_ns, "C++ wall-clock nanoseconds of every tick (N,) int64")
      .def("__repr__",
           [](const HapticStepTrace& t) { return "HapticStepTrace(ticks=" + std::to_string(t.rows.size()) + ")"; });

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
      .def("validate", &HandleDynamicsParams::Validate, "Raise ValueError naming the first bad field.")
      .def(FieldPickle("HandleDynamicsParams", &HandleDynamicsParams::mass_kg, &HandleDynamicsParams::damping_n_s_per_m,
                       &HandleDynamicsParams::dt_s, &HandleDynamicsParams::contact, &HandleDynamicsParams::request));

  py::class_<HandleState>(m, "HandleState",
                          "Mutable handle state: tip position, velocity, impedance state. One caller at a time: tick() "
                          "releases the GIL while it updates the state.")
      .def(py::init<>())
      .def_property(
          "position_m", [](const HandleState& s) { return FromVector3(s.position_m); },
          [](HandleState& s, const ArrayLike& v) { s.position_m = ToVector3(v, "position_m"); },
          "inner pipe tip centre, world (3,), m")
      .def_property(
          "velocity_m_per_s", [](const HandleState& s) { return FromVector3(s.velocity_m_per_s); },
          [](HandleState& s, const ArrayLike& v) { s.velocity_m_per_s = ToVector3(v, "velocity_m_per_s"); },
          "handle velocity, world (3,), m/s")
      .def_readonly("impedance", &HandleState::impedance, "Eq. 1/2 impedance state (read-only)")
      .def(
          "T_world_inner", [](const HandleState& s) { return FromPose(s.T_world_inner()); },
          "The inner pipe's pose (4, 4): a pure translation to position_m.")
      .def(
          "copy", [](const HandleState& s) { return HandleState(s); }, "An independent copy.");

  py::class_<HandleDynamics>(m, "HandleDynamics",
                             "Translating handle driven by a commanded force plus the Eq. 1 contact force "
                             "(semi-implicit Euler at dt_s).")
      .def(py::init<const PipeScene&, const HandleDynamicsParams&>(), py::arg("scene"),
           py::arg_v("params", HandleDynamicsParams(), "HandleDynamicsParams()"))
      .def_property_readonly("params", &HandleDynamics::params)
      .def(
          "tick",
          [](const HandleDynamics& d, HandleState& state, const ArrayLike& T_world_outer,
             const ArrayLike& applied_force_n) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Vector3d force = ToVector3(applied_force_n, "applied_force_n");
            HandleTickOutput out;
            {
              py::gil_scoped_release release;
              d.Tick(state, outer, force, &out);
            }
            return out;
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("applied_force_n"),
          "Advance `state` one tick under applied_force_n (3,) N; returns a HandleTickOutput.");

  py::class_<HapticStepParams>(m, "HapticStepParams", "Haptic tick, contact request, estimator, Eq. 1-9 parameters.")
      .def(py::init<>())
      .def_readwrite("dt_s", &HapticStepParams::dt_s)
      .def_readwrite("contact", &HapticStepParams::contact)
      .def_readwrite("normal_estimator", &HapticStepParams::normal_estimator)
      .def_readwrite("contact_force", &HapticStepParams::contact_force)
      .def_readwrite("impedance", &HapticStepParams::impedance)
      .def("validate", &HapticStepParams::Validate)
      .def(FieldPickle("HapticStepParams", &HapticStepParams::dt_s, &HapticStepParams::contact,
                       &HapticStepParams::normal_estimator, &HapticStepParams::contact_force,
                       &HapticStepParams::impedance));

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
          [](const HapticStep& s, HapticStepState& state, const ArrayLike& T_world_outer,
             const ArrayLike& T_world_inner) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const Eigen::Isometry3d inner = ToPose(T_world_inner, "T_world_inner");
            HapticStepOutput out;
            {
              py::gil_scoped_release release;
              s.Step(state, outer, inner, &out);
            }
            return out;
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("T_world_inner"),
          "Advance one haptic tick with the inner pipe at T_world_inner; returns a HapticStepOutput.")
      .def(
          "run",
          [](const HapticStep& s, HapticStepState& state, const ArrayLike& T_world_outer,
             const ArrayLike& T_world_inner) {
            const Eigen::Isometry3d outer = ToPose(T_world_outer, "T_world_outer");
            const std::vector<Eigen::Isometry3d> path = ToPoses(T_world_inner, "T_world_inner");
            HapticStepTrace trace;
            std::vector<std::int64_t> ns;
            {
              py::gil_scoped_release release;
              s.Run(state, outer, path, &trace.rows, &ns);
            }
            trace.step_ns = ToArray(ns);
            trace.step_ns.attr("flags").attr("writeable") = false;
            return trace;
          },
          py::arg("state"), py::arg("T_world_outer"), py::arg("T_world_inner"),
          "Run one tick per pose of T_world_inner (N, 4, 4); returns a HapticStepTrace (one row per tick, "
          "including step_ns, the C++ wall-clock nanoseconds of every tick).");

  BindPipeBody6Dof(m);
}

}  // namespace hapticsim::bindings
