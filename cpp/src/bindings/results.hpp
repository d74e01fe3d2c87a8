// Result structs of the core as Python classes with read-only typed attributes. Each struct's
// fields are listed once, in its Fields<T>::Visit below; the single-result class (one attribute per
// field) and the stacked class (one numpy column per field, rows = ticks or environments) are both
// generated from that list, so a field added to a struct is added to Python in one line.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>

#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "convert.hpp"
#include "hapticsim/dci/haptic_loop.hpp"
#include "hapticsim/dynamics/handle_dynamics.hpp"
#include "hapticsim/dynamics/haptic_step.hpp"
#include "hapticsim/dynamics/pipe_body_6dof.hpp"
#include "hapticsim/env/pipe_insertion.hpp"
#include "hapticsim/env/pipe_insertion_6d.hpp"

namespace hapticsim::bindings {

// Specialised per result struct: Visit(v) calls v(name, &T::member, doc) for every field.
template <typename T>
struct Fields;

// ---- the field lists ----------------------------------------------------------------------------------

template <>
struct Fields<HandleTickOutput> {
  template <typename V>
  static void Visit(V&& v) {
    using T = HandleTickOutput;
    v("in_collision", &T::in_collision, "δ_coll at the start of the tick");
    v("delta_mov", &T::delta_mov, "δ_mov (0 or 1; 0 without contact)");
    v("pad_contact", &T::pad_contact, "the inner pipe touches the pad");
    v("depth_m", &T::depth_m, "deepest penetration (m)");
    v("contact_point_world_m", &T::contact_point_world_m, "deepest contact point, world (3,), m");
    v("detection_normal_world", &T::detection_normal_world, "its detection normal, world (3,); 0 without contact");
    v("contact_force_n", &T::contact_force_n, "F_contact on the handle (Eq. 1 minus g_c), world (3,), N");
  }
};

template <>
struct Fields<HapticStepOutput> {
  template <typename V>
  static void Visit(V&& v) {
    using T = HapticStepOutput;
    v("in_collision", &T::in_collision, "δ_coll");
    v("delta_mov", &T::delta_mov, "δ_mov (0 without contact)");
    v("onset", &T::onset, "δ_coll turned on at this frame (the pre-collision frame)");
    v("pad_contact", &T::pad_contact, "the inner pipe touches the pad");
    v("num_contacts", &T::num_contacts, "contacts found");
    v("depth_m", &T::depth_m, "deepest penetration (m)");
    v("contact_point_world_m", &T::contact_point_world_m, "pt_closest, world (3,), m");
    v("contact_normal_world", &T::contact_normal_world, "Eq. 6 normal estimate (3,); 0 without contact");
    v("detection_normal_world", &T::detection_normal_world, "FCL's normal (3,); 0 without contact");
    v("normal_fallback", &T::normal_fallback, "fewer than 3 usable ray hits: FCL's normal was used");
    v("velocity_m_per_s", &T::velocity_m_per_s, "handle velocity (3,), m/s");
    v("impulse_magnitude_n", &T::impulse_magnitude_n, "Eq. 3 (N)");
    v("impulse_n", &T::impulse_n, "Eq. 7-8 impulse (3,), N");
    v("contact_force_n", &T::contact_force_n, "F_on (3,), N");
    v("normal_force_n", &T::normal_force_n, "Eq. 9 normal part (3,), N");
    v("friction_force_n", &T::friction_force_n, "Eq. 9 friction part (3,), N");
    v("rendered_force_n", &T::rendered_force_n, "Eq. 1 force on the handle (3,), N");
  }
};

template <>
struct Fields<StepResult> {
  template <typename V>
  static void Visit(V&& v) {
    using T = StepResult;
    v("reward", &T::reward, "Eq. 11 plus the task term");
    v("terminated", &T::terminated, "success");
    v("truncated", &T::truncated, "max_episode_steps reached without success");
    v("success", &T::success, "the inner pipe touched the pad during the step");
    v("contact_ticks", &T::contact_ticks, "ticks of the step with δ_coll = 1");
    v("max_depth_m", &T::max_depth_m, "deepest penetration during the step (m)");
    v("normal_force_n", &T::normal_force_n, "Eq. 9 normal force of the step (3,), N");
    v("friction_force_n", &T::friction_force_n, "Eq. 9 friction force of the step (3,), N");
    v("applied_force_n", &T::applied_force_n, "the clipped, scaled action (3,), N");
  }
};

template <>
struct Fields<StepResult6D> {
  template <typename V>
  static void Visit(V&& v) {
    using T = StepResult6D;
    v("reward", &T::reward, "Eq. 11 plus the task term");
    v("terminated", &T::terminated, "success");
    v("truncated", &T::truncated, "max_episode_steps reached without success");
    v("success", &T::success, "the pipe touched the pad during the step");
    v("contact_ticks", &T::contact_ticks, "ticks of the step with a contact");
    v("max_depth_m", &T::max_depth_m, "deepest penetration during the step (m)");
    v("num_contacts", &T::num_contacts, "contact points at the step's last tick");
    v("tilt_rad", &T::tilt_rad, "the pipe's tilt from the bore axis after the step (rad)");
    v("normal_force_n", &T::normal_force_n, "the step's mean Eq. 9 normal force (3,), N");
    v("friction_force_n", &T::friction_force_n, "the step's mean Eq. 9 friction force (3,), N");
    v("contact_torque_n_m", &T::contact_torque_n_m,
      "the step's mean contact torque about the centre of mass (3,), N·m");
    v("applied_force_n", &T::applied_force_n, "the clipped, scaled force of the action (3,), N");
    v("applied_torque_n_m", &T::applied_torque_n_m, "the clipped, scaled torque of the action (3,), N·m");
    v("tick_refused", &T::tick_refused, "a tick the body refused ended the episode (batched steps only)");
  }
};

template <>
struct Fields<TickStats> {
  template <typename V>
  static void Visit(V&& v) {
    using T = TickStats;
    v("ticks", &T::ticks, "ticks run since the last reset_stats");
    v("periods", &T::periods, "tick periods measured (real time only)");
    v("median_period_us", &T::median_period_us, "median tick period (us; 0 when none measured)");
    v("p99_period_us", &T::p99_period_us, "99th percentile tick period (us)");
    v("max_period_us", &T::max_period_us, "longest tick period (us)");
    v("overruns", &T::overruns, "real-time ticks whose compute exceeded tick_budget_s");
    v("non_finite_events", &T::non_finite_events, "ticks whose feedback was non-finite (rendered zero)");
    v("clamped_ticks", &T::clamped_ticks, "ticks whose feedback was clamped to feedback_limit_n");
    v("rate_limited_ticks", &T::rate_limited_ticks, "ticks whose feedback change was rate-limited");
    v("max_compute_us", &T::max_compute_us, "longest tick compute (us; real time only)");
    v("compute_samples", &T::compute_samples, "tick computes measured (real time only)");
    v("median_compute_us", &T::median_compute_us, "median tick compute (us, 1 us resolution; 0 when none)");
    v("p99_compute_us", &T::p99_compute_us, "99th percentile tick compute (us, 1 us resolution)");
    v("realtime_priority_applied", &T::realtime_priority_applied,
      "a real-time step ran at SCHED_FIFO realtime_priority and none was refused");
    v("realtime_priority_refusal", &T::realtime_priority_refusal, "the OS's first refusal ('' when none)");
  }
};

template <>
struct Fields<BridgeCounters> {
  template <typename V>
  static void Visit(V&& v) {
    using T = BridgeCounters;
    v("received", &T::received, "datagrams read");
    v("accepted", &T::accepted, "valid, fresh state datagrams (each answered)");
    v("malformed", &T::malformed, "wrong size, magic, version or kind, or non-finite: dropped");
    v("out_of_range", &T::out_of_range, "position or speed beyond the bounds: dropped");
    v("stale", &T::stale, "duplicate, reordered or older than max_age_s: ignored");
    v("replies", &T::replies, "force datagrams sent");
    v("watchdog_trips", &T::watchdog_trips, "silences longer than watchdog_s");
    v("answer_samples", &T::answer_samples, "replies timed from their datagram's arrival at the socket");
    v("median_answer_us", &T::median_answer_us, "median arrival-to-reply time (us, 1 us resolution)");
    v("p99_answer_us", &T::p99_answer_us, "99th percentile arrival-to-reply time (us, 1 us resolution)");
    v("max_answer_us", &T::max_answer_us, "longest arrival-to-reply time (us)");
  }
};

template <>
struct Fields<DeviceInput> {
  template <typename V>
  static void Visit(V&& v) {
    using T = DeviceInput;
    v("accepted", &T::accepted, "accepted datagrams so far (changes when a new state arrives)");
    v("seq", &T::seq, "seq of the newest accepted state");
    v("position_m", &T::position_m, "its handle position (3,), world, m");
    v("velocity_m_per_s", &T::velocity_m_per_s, "its handle velocity (3,), m/s");
    v("buttons", &T::buttons, "its button bits");
    v("age_s", &T::age_s, "time since it was received (s; inf before the first)");
    v("watchdog_tripped", &T::watchdog_tripped, "no accepted datagram for watchdog_s (True before the first)");
    v("last_trip_silence_s", &T::last_trip_silence_s, "silence when the watchdog last tripped (s; 0 before)");
  }
};

template <>
struct Fields<TickEvent> {
  template <typename V>
  static void Visit(V&& v) {
    using T = TickEvent;
    v("tick", &T::tick, "tick index since the last reset_stats");
    v("kind", &T::kind, "'overrun' or 'non_finite'");
    v("value", &T::value, "overrun: compute time (us); non_finite: 0");
  }
};

template <>
struct Fields<RealtimeScheduling> {
  template <typename V>
  static void Visit(V&& v) {
    using T = RealtimeScheduling;
    v("requested_priority", &T::requested_priority, "SCHED_FIFO priority asked for (0 = normal scheduling)");
    v("applied", &T::applied, "the thread runs at it");
    v("refusal", &T::refusal, "the OS's message when it refused ('' otherwise)");
  }
};

template <>
struct Fields<FeedbackFlags> {
  template <typename V>
  static void Visit(V&& v) {
    using T = FeedbackFlags;
    v("non_finite", &T::non_finite, "the raw force was non-finite: zero rendered");
    v("clamped", &T::clamped, "clamped to feedback_limit_n");
    v("rate_limited", &T::rate_limited, "its change was rate-limited");
  }
};

template <>
struct Fields<ContactPointForce> {
  template <typename V>
  static void Visit(V&& v) {
    using T = ContactPointForce;
    v("position_world_m", &T::position_world_m, "contact point, world (3,), m");
    v("normal_world", &T::normal_world, "normal out of the outer pipe, towards the inner (3,)");
    v("depth_m", &T::depth_m, "the feature's penetration (m)");
    v("onset", &T::onset, "the point's first tick");
    v("delta_mov", &T::delta_mov, "δ_mov at the point (0 or 1)");
    v("force_n", &T::force_n, "Eq. 1 force on the pipe at the point (3,), N");
    v("normal_force_n", &T::normal_force_n, "its normal part (3,), N");
    v("friction_force_n", &T::friction_force_n, "its friction part (3,), N");
    v("slip_velocity_m_per_s", &T::slip_velocity_m_per_s, "the pipe surface's velocity along the wall (3,), m/s");
  }
};

// T_world_inner, T_world_handle (4, 4) and the contacts list are added in bind_dynamics.cpp.
template <>
struct Fields<PipeStep6DofOutput> {
  template <typename V>
  static void Visit(V&& v) {
    using T = PipeStep6DofOutput;
    v("tip_position_world_m", &T::tip_position_world_m, "tip centre after the tick, world (3,), m");
    v("axis_world", &T::axis_world, "pipe axis (frame I's +x) after the tick (3,)");
    v("centre_of_mass_world_m", &T::centre_of_mass_world_m, "centre of mass after the tick (3,), m");
    v("velocity_m_per_s", &T::velocity_m_per_s, "centre-of-mass velocity after the tick (3,), m/s");
    v("angular_velocity_rad_per_s", &T::angular_velocity_rad_per_s, "angular velocity after the tick (3,), rad/s");
    v("tilt_rad", &T::tilt_rad, "angle between the pipe axis and the bore axis after the tick (rad)");
    v("in_collision", &T::in_collision, "δ_coll at the start of the tick");
    v("pad_contact", &T::pad_contact, "the pipe touches the pad");
    v("num_contacts", &T::num_contacts, "contact points (features) rendered");
    v("max_depth_m", &T::max_depth_m, "deepest penetration (m)");
    v("contact_force_n", &T::contact_force_n, "net contact force on the pipe (3,), N");
    v("contact_torque_n_m", &T::contact_torque_n_m, "net contact torque about the centre of mass (3,), N·m");
    v("grip_force_n", &T::grip_force_n, "grip force on the pipe at C_I (3,), N");
    v("grip_torque_n_m", &T::grip_torque_n_m, "grip torque on the pipe about C_I (3,), N·m");
    v("grip_deflection_m", &T::grip_deflection_m, "grip translation δ = C_I − C_H (3,), m");
    v("grip_rotation_rad", &T::grip_rotation_rad, "grip rotation vector φ (3,), rad");
  }
};

// ---- one result: read-only attributes ---------------------------------------------------------------

template <typename T, typename M>
void DefField(py::class_<T>& cls, const char* name, M T::*member, const char* doc) {
  if constexpr (std::is_same_v<M, Eigen::Vector3d>) {
    cls.def_property_readonly(
        name, [member](const T& o) { return FromVector3(o.*member); }, doc);
  } else {
    cls.def_readonly(name, member, doc);
  }
}

inline std::string ReprValue(bool v) { return v ? "True" : "False"; }
inline std::string ReprValue(int v) { return std::to_string(v); }
inline std::string ReprValue(std::int64_t v) { return std::to_string(v); }
inline std::string ReprValue(std::uint32_t v) { return std::to_string(v); }
inline std::string ReprValue(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}
inline std::string ReprValue(const std::string& v) { return py::repr(py::str(v)).cast<std::string>(); }
inline std::string ReprValue(const Eigen::Vector3d& v) {
  return "[" + ReprValue(v[0]) + ", " + ReprValue(v[1]) + ", " + ReprValue(v[2]) + "]";
}

// "Name(field=value, ...)" over every field, vectors as [x, y, z] (6 significant digits).
template <typename T>
std::string Repr(const char* class_name, const T& o) {
  std::string s = std::string(class_name) + "(";
  bool first = true;
  Fields<T>::Visit([&](const char* name, auto member, const char*) {
    s += (first ? "" : ", ") + std::string(name) + "=" + ReprValue(o.*member);
    first = false;
  });
  return s + ")";
}

// The field names in declaration order, as a tuple (the class attribute _fields, as namedtuple's).
template <typename T>
py::tuple FieldNames() {
  py::list names;
  Fields<T>::Visit([&](const char* name, auto, const char*) { names.append(name); });
  return py::tuple(names);
}

// Binds T as a Python class without a constructor (results come from the core).
template <typename T>
py::class_<T> BindResult(py::module_& m, const char* name, const char* doc) {
  py::class_<T> cls(m, name, doc);
  cls.attr("_fields") = FieldNames<T>();
  Fields<T>::Visit(
      [&](const char* field, auto member, const char* field_doc) { DefField(cls, field, member, field_doc); });
  cls.def("__repr__", [name](const T& o) { return Repr(name, o); });
  return cls;
}

// ---- many results: one numpy column per field -------------------------------------------------------

// The numpy type of a column of M.
template <typename M>
struct Column;
template <>
struct Column<bool> {
  using type = py::array_t<bool>;
};
template <>
struct Column<int> {
  using type = py::array_t<std::int32_t>;
};
template <>
struct Column<std::int64_t> {
  using type = py::array_t<std::int64_t>;
};
template <>
struct Column<double> {
  using type = py::array_t<double>;
};
template <>
struct Column<Eigen::Vector3d> {
  using type = py::array_t<double>;
};

template <typename T, typename M>
typename Column<M>::type StackColumn(const std::vector<T>& rows, M T::*member) {
  const auto n = static_cast<py::ssize_t>(rows.size());
  if constexpr (std::is_same_v<M, Eigen::Vector3d>) {
    py::array_t<double> a({n, py::ssize_t{3}});
    auto w = a.template mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& v = rows[static_cast<size_t>(i)].*member;
      for (int j = 0; j < 3; ++j) w(i, j) = v[j];
    }
    return a;
  } else {
    typename Column<M>::type a(n);
    auto w = a.template mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i)
      w(i) = static_cast<typename Column<M>::type::value_type>(rows[static_cast<size_t>(i)].*member);
    return a;
  }
}

// Results of many ticks or environments. Each column is built on first access and then cached
// read-only (the rows never change), so indexing a column in a loop costs one conversion.
template <typename T>
struct Rows {
  std::vector<T> rows;
  std::vector<py::object> columns;  // one slot per field, empty until read
};

template <typename Holder, typename T>
void DefColumns(py::class_<Holder>& cls, const char* shape_doc) {
  int index = 0;
  Fields<T>::Visit([&](const char* name, auto member, const char* doc) {
    using M = std::remove_reference_t<decltype(std::declval<T>().*member)>;
    const int k = index++;
    cls.def_property_readonly(
        name,
        [member, k](Holder& h) -> typename Column<M>::type {
          Rows<T>& r = h;
          if (r.columns.size() <= static_cast<size_t>(k)) r.columns.resize(static_cast<size_t>(k) + 1);
          py::object& slot = r.columns[static_cast<size_t>(k)];
          if (!slot) {
            typename Column<M>::type a = StackColumn(r.rows, member);
            a.attr("flags").attr("writeable") = false;
            slot = a;
          }
          return py::reinterpret_borrow<typename Column<M>::type>(slot);
        },
        (std::string(doc) + " " + shape_doc).c_str());
  });
  cls.def("__len__", [](const Holder& h) { return static_cast<const Rows<T>&>(h).rows.size(); });
  cls.attr("_fields") = FieldNames<T>();
}

}  // namespace hapticsim::bindings
