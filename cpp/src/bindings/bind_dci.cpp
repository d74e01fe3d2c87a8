// Bindings for hapticsim/dci/haptic_loop.hpp (the 1 kHz haptic loop of the demonstration phase):
// conversion and shape checks only; the GIL is released around every step (real-time mode sleeps
// in there), so a HapticLoop and its TaskState must be used by one caller at a time.
#include <pybind11/stl.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/common/checks.hpp"
#include "hapticsim/dci/device_bridge.hpp"
#include "hapticsim/dci/haptic_loop.hpp"
#include "results.hpp"

namespace hapticsim::bindings {

void BindDci(py::module_& m) {
  BindResult<TickStats>(m, "TickStats", "Haptic loop statistics since the last reset_stats (read-only).");
  BindResult<TickEvent>(m, "TickEvent", "One logged safety event of the haptic loop (read-only).");
  BindResult<FeedbackFlags>(m, "FeedbackFlags", "What the safety rules did to one tick's feedback (read-only).");
  BindResult<BridgeCounters>(m, "BridgeCounters", "What the device bridge did with the datagrams (read-only).");
  BindResult<DeviceInput>(m, "DeviceInput", "The device bridge's newest accepted device state (read-only).");
  BindResult<RealtimeScheduling>(m, "RealtimeScheduling",
                                 "What became of a thread's request for SCHED_FIFO scheduling (read-only).");

  py::class_<DeviceBridgeParams>(m, "DeviceBridgeParams", "Device bridge options: address and the safety bounds.")
      .def(py::init([](const std::string& host, int port, double max_age_s, double watchdog_s, double max_position_m,
                       double max_speed_m_per_s, int realtime_priority) {
             DeviceBridgeParams p;
             p.host = host;
             p.port = port;
             p.max_age_s = max_age_s;
             p.watchdog_s = watchdog_s;
             p.max_position_m = max_position_m;
             p.max_speed_m_per_s = max_speed_m_per_s;
             p.realtime_priority = realtime_priority;
             p.Validate();
             return p;
           }),
           py::kw_only(), py::arg("host") = DeviceBridgeParams().host, py::arg("port") = DeviceBridgeParams().port,
           py::arg("max_age_s") = DeviceBridgeParams().max_age_s,
           py::arg("watchdog_s") = DeviceBridgeParams().watchdog_s,
           py::arg("max_position_m") = DeviceBridgeParams().max_position_m,
           py::arg("max_speed_m_per_s") = DeviceBridgeParams().max_speed_m_per_s,
           py::arg("realtime_priority") = DeviceBridgeParams().realtime_priority)
      .def_readonly("host", &DeviceBridgeParams::host, "IPv4 address bound")
      .def_readonly("port", &DeviceBridgeParams::port, "UDP port asked for (0 = any free port)")
      .def_readonly("max_age_s", &DeviceBridgeParams::max_age_s, "older datagrams are ignored (s)")
      .def_readonly("watchdog_s", &DeviceBridgeParams::watchdog_s, "silence that releases the input (s)")
      .def_readonly("max_position_m", &DeviceBridgeParams::max_position_m, "|position| bound (m)")
      .def_readonly("max_speed_m_per_s", &DeviceBridgeParams::max_speed_m_per_s, "|velocity| bound (m/s)")
      .def_readonly("realtime_priority", &DeviceBridgeParams::realtime_priority,
                    "the receive thread's SCHED_FIFO priority (1..99; 0 = normal scheduling)");

  py::class_<DeviceBridge>(m, "DeviceBridge",
                           "The simulation side of the UDP device bridge: its receive thread (start_receiver) "
                           "answers each datagram at once with the reply the attached HapticLoop sets every tick; "
                           "without one, the loop's thread answers (HapticLoop.attach_bridge).")
      .def(py::init<const DeviceBridgeParams&>(), py::arg("params"))
      .def_property_readonly("port", &DeviceBridge::port, "the bound UDP port")
      .def_property_readonly("params", &DeviceBridge::params)
      .def("input", &DeviceBridge::Input, "The newest accepted device state (a DeviceInput; any thread).")
      .def_property_readonly("counters", &DeviceBridge::counters, "BridgeCounters (a copy; any thread)")
      .def(
          "service_for",
          [](DeviceBridge& bridge, double seconds) {
            RequireNonNegative("seconds", seconds);
            py::gil_scoped_release release;
            bridge.ServiceUntil(DeviceBridge::Clock::now() + std::chrono::duration_cast<DeviceBridge::Clock::duration>(
                                                                 std::chrono::duration<double>(seconds)));
          },
          py::arg("seconds"),
          "Answer datagrams for `seconds` (>= 0) with the current reply, releasing the GIL (only waits while "
          "the receive thread runs). For a bridge with no receive thread and no running loop.")
      .def(
          "set_reply",
          [](DeviceBridge& bridge, const ArrayLike& force, std::uint32_t flags) {
            bridge.SetReply(ToVector3(force, "force_n"), flags);
          },
          py::arg("force_n"), py::arg("flags") = 0, "What the following replies carry: force (3,) N and flags.")
      .def(
          "start_receiver",
          [](DeviceBridge& bridge) {
            py::gil_scoped_release release;
            bridge.StartReceiver();
          },
          "Start the receive thread (idempotent): it answers every datagram at once, at SCHED_FIFO "
          "params.realtime_priority when > 0 and the OS allows it (see receiver_scheduling).")
      .def_property_readonly("receiver_running", &DeviceBridge::receiver_running)
      .def_property_readonly("receiver_scheduling", &DeviceBridge::receiver_scheduling,
                             "RealtimeScheduling of the receive thread (final once start_receiver returned)")
      .def("reset_answer_times", &DeviceBridge::ResetAnswerTimes,
           "Clear the arrival-to-reply times (counters.answer_*); any thread.")
      .def("close", &DeviceBridge::Close, "Close the socket (idempotent).")
      .def_readonly_static("FLAG_WATCHDOG", &DeviceBridge::kFlagWatchdog)
      .def_readonly_static("FLAG_NOT_STEPPING", &DeviceBridge::kFlagNotStepping);

  py::class_<HapticLoopParams>(m, "HapticLoopParams",
                               "Haptic loop options: real-time pacing and the feedback safety limits.")
      .def(py::init([](bool realtime, double feedback_limit_n, double feedback_rate_limit_n_per_tick,
                       double tick_budget_s, int realtime_priority) {
             HapticLoopParams p;
             p.realtime = realtime;
             p.feedback_limit_n = feedback_limit_n;
             p.feedback_rate_limit_n_per_tick = feedback_rate_limit_n_per_tick;
             p.tick_budget_s = tick_budget_s;
             p.realtime_priority = realtime_priority;
             p.Validate();
             return p;
           }),
           py::kw_only(), py::arg("realtime") = HapticLoopParams().realtime,
           py::arg("feedback_limit_n") = HapticLoopParams().feedback_limit_n,
           py::arg("feedback_rate_limit_n_per_tick") = HapticLoopParams().feedback_rate_limit_n_per_tick,
           py::arg("tick_budget_s") = HapticLoopParams().tick_budget_s,
           py::arg("realtime_priority") = HapticLoopParams().realtime_priority)
      .def_readwrite("realtime", &HapticLoopParams::realtime, "pace ticks at the task's dt_s (1 kHz)")
      .def_readwrite("feedback_limit_n", &HapticLoopParams::feedback_limit_n, "max |rendered force| (N), > 0")
      .def_readwrite("feedback_rate_limit_n_per_tick", &HapticLoopParams::feedback_rate_limit_n_per_tick,
                     "max |change| of the rendered force per tick (N), > 0")
      .def_readwrite("tick_budget_s", &HapticLoopParams::tick_budget_s,
                     "compute budget of one tick (s), > 0; a real-time tick over it renders zero")
      .def_readwrite("realtime_priority", &HapticLoopParams::realtime_priority,
                     "SCHED_FIFO priority of the stepping thread inside step/idle in real time (1..99; 0 = "
                     "normal scheduling); a refusal is reported in stats, never raised")
      .def("validate", &HapticLoopParams::Validate, "Raise ValueError naming the first bad field.");

  m.def(
      "safe_feedback",
      [](const ArrayLike& raw, const ArrayLike& previous, const HapticLoopParams& params) {
        FeedbackFlags flags;
        const Eigen::Vector3d f =
            SafeFeedback(ToVector3(raw, "raw_force_n"), ToVector3(previous, "previous_rendered_n"), params, &flags);
        return py::make_tuple(FromVector3(f), flags);
      },
      py::arg("raw_force_n"), py::arg("previous_rendered_n"), py::arg("params"),
      "The force (3,) to render given the raw contact force and the previous rendered one: non-finite -> 0, "
      "clamped in norm, rate-limited; returns (force, FeedbackFlags).");

  py::class_<HapticLoop>(m, "HapticLoop",
                         "One decision step of a PipeInsertionTask with the operator's force held over its 1 kHz "
                         "ticks and the safe feedback force of every tick (simulated or real time). One caller "
                         "at a time: step() releases the GIL.")
      .def(py::init<const PipeInsertionTask&, const HapticLoopParams&>(), py::arg("task"),
           py::arg_v("params", HapticLoopParams(), "HapticLoopParams()"), py::keep_alive<1, 2>())
      .def_property_readonly("params", &HapticLoop::params)
      .def(
          "step",
          [](HapticLoop& loop, TaskState& state, const ArrayLike& action) {
            const Eigen::Vector3d a = ToVector3(action, "action");
            py::array_t<double> obs(static_cast<py::ssize_t>(loop.task().obs_dim()));
            double* p = obs.mutable_data();
            StepResult r;
            Eigen::Matrix<double, Eigen::Dynamic, 3> feedback;
            {
              py::gil_scoped_release release;
              loop.Step(state, a.data(), p, &r, &feedback);
            }
            py::array_t<double> fb({static_cast<py::ssize_t>(feedback.rows()), py::ssize_t{3}});
            auto w = fb.mutable_unchecked<2>();
            for (Eigen::Index i = 0; i < feedback.rows(); ++i) {
              for (int k = 0; k < 3; ++k) w(i, k) = feedback(i, k);
            }
            return py::make_tuple(obs, r.reward, r.terminated, r.truncated, r, fb);
          },
          py::arg("state"), py::arg("action"),
          "One decision step with action (3,) held over its ticks; returns (obs, reward, terminated, truncated, "
          "result, feedback): result a StepResult, feedback (ticks, 3) the safe force (N, world) rendered at "
          "each tick (decision_period_ticks rows, fewer on the success step). The last tick's contact state is "
          "state.last_tick. Same errors as PipeInsertionTask.step.")
      .def(
          "observe",
          [](const HapticLoop& loop, const TaskState& state, ObsMode mode, std::optional<DistanceObs> distance) {
            const DistanceObs layout = distance.value_or(loop.task().params().distance_obs);
            py::array_t<double> obs(static_cast<py::ssize_t>(ObservationDim(mode, layout)));
            double* p = obs.mutable_data();
            {
              py::gil_scoped_release release;
              loop.task().ObserveAs(state, mode, layout, p);
            }
            return obs;
          },
          py::arg("state"), py::arg("obs_mode"), py::arg("distance_obs") = py::none(),
          "The observation of `state` in layout `obs_mode` with `distance_obs` (None = the task's own; float64), "
          "exactly what a task of that layout returns.")
      .def_property_readonly(
          "last_feedback_n", [](const HapticLoop& loop) { return FromVector3(loop.last_feedback_n()); },
          "(3,) force rendered on the last tick (N, world)")
      .def_property_readonly(
          "stats", [](const HapticLoop& loop) { return loop.stats(); }, "TickStats (a copy)")
      .def_property_readonly(
          "events", [](const HapticLoop& loop) { return loop.events(); },
          "Logged safety events (at most 1000): a list of TickEvent (copies).")
      .def(
          "attach_bridge", [](HapticLoop& loop, DeviceBridge& bridge) { loop.AttachBridge(&bridge); },
          py::arg("bridge"), py::keep_alive<1, 2>(),
          "Set `bridge`'s reply (a DeviceBridge) to every tick's rendered force; unless its receive thread runs, "
          "also answer it from the thread that steps this loop (while waiting for each tick and in idle()). "
          "Call between steps only.")
      .def(
          "detach_bridge", [](HapticLoop& loop) { loop.AttachBridge(nullptr); },
          "Stop answering the attached bridge (if any). Call between steps only.")
      .def(
          "idle",
          [](HapticLoop& loop, double seconds) {
            py::gil_scoped_release release;
            loop.Idle(seconds);
          },
          py::arg("seconds"),
          "Wait `seconds` of wall-clock time without stepping (GIL released); the attached bridge answers "
          "zero force and DeviceBridge.FLAG_NOT_STEPPING meanwhile.")
      .def("reset_stats", &HapticLoop::ResetStats,
           "Clear statistics, events, the real-time schedule and the feedback history.");
}

}  // namespace hapticsim::bindings
