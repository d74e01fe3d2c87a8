// Bindings for hapticsim/env/: the reward (Eq. 11), the 3-DOF and 6-DOF pipe-insertion tasks, their
// state arrays and their batched steppers (one template each for a task and a batch), with the step
// results as read-only classes (results.hpp). Conversion and shape checks only; the GIL is released
// around every physics call, so a task state or a batch stepper must be used by one caller at a time.
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "hapticsim/env/batch.hpp"
#include "hapticsim/env/pipe_insertion.hpp"
#include "hapticsim/env/pipe_insertion_6d.hpp"
#include "hapticsim/env/reward.hpp"
#include "hapticsim/env/state_io.hpp"
#include "hapticsim/env/state_io_6d.hpp"
#include "pickle.hpp"
#include "results.hpp"

namespace hapticsim::bindings {

namespace {

py::array_t<double> NewObs(int dim) { return py::array_t<double>(static_cast<py::ssize_t>(dim)); }

py::array_t<double> ToArray(const std::vector<double>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// A task state from its array (state_io.hpp, state_io_6d.hpp): ValueError naming the field.
template <typename State>
State StateFromArray(const py::handle& data) {
  const DoubleArray a = AsArray(data, "state", {-1});
  State s;
  SetTaskState(s, a.data(), static_cast<std::size_t>(a.shape(0)));
  return s;
}

// A batch stepper rebuilt from its model, its size and its environments' states.
template <typename Task>
std::unique_ptr<BasicBatchStepper<Task>> BatchFromPickle(const py::tuple& t) {
  using Batch = BasicBatchStepper<Task>;
  CheckPickleSize(t, 5, BatchTraits<Task>::kName);
  auto b = std::make_unique<Batch>(t[0].cast<PipeScene>(), t[1].cast<typename Batch::Params>(), t[2].cast<int>(),
                                   t[3].cast<int>());
  const DoubleArray states = AsArray(t[4], "states", {b->num_envs(), Batch::kStateSize});
  b->SetStates(states.data(), static_cast<std::size_t>(states.shape(0)), static_cast<std::size_t>(states.shape(1)));
  return b;
}

template <typename Task>
py::array_t<double> StatesArray(const BasicBatchStepper<Task>& b) {
  const std::vector<double> all = b.GetStates();
  py::array_t<double> out(
      {static_cast<py::ssize_t>(b.num_envs()), static_cast<py::ssize_t>(BasicBatchStepper<Task>::kStateSize)});
  std::copy(all.begin(), all.end(), out.mutable_data());
  return out;
}

// A batch stepper's step result: one task result per environment and the observations.
template <typename Task>
struct BatchStepResultOf : Rows<typename BatchTraits<Task>::Result> {
  py::array_t<double> obs;
  std::vector<std::string> refusals;  // per environment: a refused tick's message, "" for none
};
using BatchStepResult = BatchStepResultOf<PipeInsertionTask>;
using BatchStepResult6D = BatchStepResultOf<PipeInsertion6DTask>;

// The state methods both task states share: copy, to_array / from_array / set_from_array, pickling.
template <typename State>
void DefStateArrayMethods(py::class_<State>& cls, const char* type_name, const char* size_name) {
  const std::string array_doc =
      std::string("The state as a (") + size_name + ",) float64 array: version, length, then the layout's fields.";
  cls.def(
         "copy", [](const State& s) { return State(s); }, "An independent copy.")
      .def(
          "to_array", [](const State& s) { return ToArray(GetTaskState(s)); }, array_doc.c_str())
      .def_static(
          "from_array", [](const ArrayLike& data) { return StateFromArray<State>(data); }, py::arg("state"),
          "A state from to_array()'s array; ValueError naming the field (size, version, non-finite values, flags "
          "not 0/1, a non-rigid T_world_outer, ...).")
      .def(
          "set_from_array", [](State& s, const ArrayLike& data) { s = StateFromArray<State>(data); }, py::arg("state"),
          "Overwrite this state with to_array()'s array (unchanged on ValueError).")
      .def(py::pickle([](const State& s) { return py::make_tuple(ToArray(GetTaskState(s))); },
                      [type_name](const py::tuple& t) {
                        CheckPickleSize(t, 1, type_name);
                        return StateFromArray<State>(t[0]);
                      }));
}

// The task model `Task` as the Python class `name`: its constructor, obs_dim, params, scene, pickling (rebuilt
// from the scene and parameters), reset and observe; the caller adds step (its action width and result).
template <typename Task>
py::class_<Task> BindTask(py::module_& m, const char* name, const char* doc, const char* params_default,
                          const char* reset_doc) {
  using Params = typename BatchTraits<Task>::Params;
  using State = typename BatchTraits<Task>::State;
  using Start = typename BatchTraits<Task>::Start;
  py::class_<Task> cls(m, name, doc);
  cls.def(py::init<const PipeScene&, const Params&>(), py::arg("scene"), py::arg_v("params", Params(), params_default))
      .def_property_readonly("obs_dim", &Task::obs_dim)
      .def_property_readonly("params", &Task::params)
      .def_property_readonly("scene", &Task::scene, "the PipeScene it was built from (a copy)")
      .def(py::pickle([](const Task& t) { return py::make_tuple(t.scene(), t.params()); },
                      [name](const py::tuple& t) {
                        CheckPickleSize(t, 2, name);
                        return std::make_unique<Task>(t[0].cast<PipeScene>(), t[1].cast<Params>());
                      }))
      .def(
          "reset",
          [](const Task& t, State& state, const Start& start) {
            py::array_t<double> obs = NewObs(t.obs_dim());
            double* p = obs.mutable_data();
            {
              py::gil_scoped_release release;
              t.Reset(state, start, p);
            }
            return obs;
          },
          py::arg("state"), py::arg("start"), reset_doc)
      .def(
          "observe",
          [](const Task& t, const State& state) {
            py::array_t<double> obs = NewObs(t.obs_dim());
            double* p = obs.mutable_data();
            {
              py::gil_scoped_release release;
              t.Observe(state, p);
            }
            return obs;
          },
          py::arg("state"), "The observation of `state` as it stands (no physics).");
  return cls;
}

// The batched stepper of `Task` as the Python class `name` (results in `result_name`).
template <typename Task>
void BindBatch(py::module_& m, const char* name, const char* result_name, const char* state_doc, const char* step_doc) {
  using Batch = BasicBatchStepper<Task>;
  using Result = typename Batch::Result;
  using Holder = BatchStepResultOf<Task>;
  py::class_<Holder> batch_result(
      m, result_name,
      (std::string(name) + ".step's results: obs (N, obs_dim) and one read-only numpy array per result field, "
                           "one row per environment.")
          .c_str());
  batch_result.def_readonly("obs", &Holder::obs, "next observations (N, obs_dim) float64 (read-only)");
  batch_result.def_readonly("refusals", &Holder::refusals,
                            "per environment, the message of a tick refused at this step (its episode truncated), "
                            "'' for none (list of str)");
  DefColumns<Holder, Result>(batch_result, "(one row per environment)");
  batch_result.def("__repr__", [result_name](const Holder& r) {
    return std::string(result_name) + "(num_envs=" + std::to_string(r.rows.size()) + ")";
  });

  const std::string set_state_doc = std::string(
      "Set environment `env`'s state from a get_state() array; ValueError "
      "naming the field (nothing changed).");
  py::class_<Batch>(m, name,
                    "N environments stepped in one call (GIL released, optional worker threads; results independent "
                    "of the thread count). No auto-reset. One caller at a time: step() releases the GIL while the "
                    "workers update the states.")
      .def(py::init<const PipeScene&, const typename Batch::Params&, int, int>(), py::arg("scene"), py::arg("params"),
           py::arg("num_envs"), py::arg("num_threads") = 1)
      .def_static("max_threads", &ThreadPool::MaxThreads,
                  "The largest num_threads accepted: max(64, 4 x hardware concurrency).")
      .def_property_readonly("num_envs", &Batch::num_envs)
      .def_property_readonly("num_threads", &Batch::num_threads)
      .def_property_readonly("obs_dim", &Batch::obs_dim)
      .def(py::pickle(
          [](const Batch& b) {
            return py::make_tuple(b.task().scene(), b.task().params(), b.num_envs(), b.num_threads(), StatesArray(b));
          },
          &BatchFromPickle<Task>))
      .def(
          "get_state", [](const Batch& b, int env) { return ToArray(b.GetState(env)); }, py::arg("env"),
          (std::string("Environment `env`'s state as ") + state_doc + ". IndexError out of range.").c_str())
      .def(
          "set_state",
          [](Batch& b, int env, const ArrayLike& data) {
            const DoubleArray a = AsArray(data, "state", {-1});
            b.SetState(env, a.data(), static_cast<std::size_t>(a.shape(0)));
          },
          py::arg("env"), py::arg("state"), set_state_doc.c_str())
      .def("get_states", &StatesArray<Task>, "Every environment's state, (num_envs, state size) float64.")
      .def(
          "set_states",
          [](Batch& b, const ArrayLike& data) {
            const DoubleArray a = AsArray(data, "states", {-1, -1});
            b.SetStates(a.data(), static_cast<std::size_t>(a.shape(0)), static_cast<std::size_t>(a.shape(1)));
          },
          py::arg("states"),
          "Set every environment's state from a get_states() array; every row is checked first (ValueError "
          "naming the env and the field; nothing changed).")
      .def(
          "reset",
          [](Batch& b, int env, const typename Batch::Start& start) {
            py::array_t<double> obs = NewObs(b.obs_dim());
            double* p = obs.mutable_data();
            {
              py::gil_scoped_release release;
              b.Reset(env, start, p);
            }
            return obs;
          },
          py::arg("env"), py::arg("start"),
          "Start environment `env`'s episode; returns its observation row (obs_dim,). IndexError out of range.")
      .def(
          "step",
          [](Batch& b, const ArrayLike& actions) {
            const py::ssize_t n = b.num_envs();
            const DoubleArray a = AsArray(actions, "actions", {n, Batch::kActionDim});
            Holder out;
            out.obs = py::array_t<double>({n, static_cast<py::ssize_t>(b.obs_dim())});
            out.rows.resize(static_cast<size_t>(n));
            out.refusals.resize(static_cast<size_t>(n));
            std::vector<double> reward(static_cast<size_t>(n));
            std::vector<std::uint8_t> terminated(static_cast<size_t>(n)), truncated(static_cast<size_t>(n)),
                success(static_cast<size_t>(n));
            double* obs = out.obs.mutable_data();
            {
              py::gil_scoped_release release;
              b.Step(a.data(), obs, reward.data(), terminated.data(), truncated.data(), success.data(), out.rows.data(),
                     out.refusals.data());
            }
            out.obs.attr("flags").attr("writeable") = false;
            return out;
          },
          py::arg("actions"), step_doc)
      .def(
          "state", [](const Batch& b, int env) { return typename Batch::State(b.state(env)); }, py::arg("env"),
          "A copy of environment `env`'s state. IndexError out of range.");
}

// The 6-DOF task (pipe_insertion_6d.hpp), its state (state_io_6d.hpp) and its batched stepper.
void BindEnv6D(py::module_& m) {
  BindResult<StepResult6D>(m, "StepResult6D", "One policy step of PipeInsertion6DTask (read-only).");
  m.attr("FORCE_OBS_DIM_6D") = kForceObsDim6D;
  m.attr("POSITION_OBS_DIM_6D") = kPositionObsDim6D;
  m.attr("VISUAL_OBS_DIM_6D") = kVisualObsDim6D;
  m.attr("ACTION_DIM_6D") = kActionDim6D;
  m.def("observation_dim_6d", &ObservationDim6D, py::arg("mode"),
        py::arg_v("distance_obs", DistanceObs::kScalar, "DistanceObs.SCALAR"),
        "Observation length of an ObsMode and DistanceObs in the 6-DOF task (FORCE 14, VISUAL 261, POSITION 5; one "
        "more each with LATERAL).");

  using P = PipeInsertion6DParams;
  py::class_<P>(m, "PipeInsertion6DParams", "Parameters of the 6-DOF pipe-insertion task.")
      .def(py::init<>())
      .def_readwrite("body", &P::body, "PipeBody6DofParams: the pipe, its grip and its contact")
      .def_readwrite("obs_mode", &P::obs_mode, "ObsMode.FORCE (14), VISUAL (261) or POSITION (5)")
      .def_readwrite("distance_obs", &P::distance_obs, "DistanceObs.SCALAR or LATERAL (+1 value: the tip's y, z)")
      .def_readwrite("visual", &P::visual, "VisualSensorParams of the VISUAL rays (cast from the pipe's frame I)")
      .def_readwrite("decision_period_ticks", &P::decision_period_ticks, "haptic ticks per policy step, >= 1")
      .def_readwrite("max_episode_steps", &P::max_episode_steps,
                     "episode limit (truncation) and the reward's MaxStep, >= 1")
      .def_readwrite("max_action_force_n", &P::max_action_force_n, "force per axis for an action of 1 (N), > 0")
      .def_readwrite("max_action_torque_n_m", &P::max_action_torque_n_m,
                     "torque per axis for an action of 1 (N·m), > 0")
      .def_readwrite("reward_equal_tolerance_n", &P::reward_equal_tolerance_n, "Eq. 11 'equal' tolerance (N), >= 0")
      .def("validate", &P::Validate, py::arg("scene"),
           "Raise ValueError naming the first bad field (body.* for the body's, against the scene's pipe).")
      .def(FieldPickle("PipeInsertion6DParams", &P::body, &P::obs_mode, &P::decision_period_ticks,
                       &P::max_episode_steps, &P::max_action_force_n, &P::max_action_torque_n_m,
                       &P::reward_equal_tolerance_n, &P::distance_obs, &P::visual));

  py::class_<StartState6D>(m, "StartState6D",
                           "6-DOF episode start: the outer pipe's pose and the inner pipe's frame I (world).")
      .def(py::init([](const std::optional<ArrayLike>& T_world_outer, const std::optional<ArrayLike>& T_world_inner) {
             StartState6D s;
             if (T_world_outer) s.T_world_outer = ToPose(*T_world_outer, "T_world_outer");
             if (T_world_inner) s.T_world_inner = ToPose(*T_world_inner, "T_world_inner");
             return s;
           }),
           py::kw_only(), py::arg("T_world_outer") = py::none(), py::arg("T_world_inner") = py::none(),
           "Defaults: identity outer pose, the pipe coaxial with its tip at (-0.2, 0.05, 0).")
      .def_property(
          "T_world_outer", [](const StartState6D& s) { return FromPose(s.T_world_outer); },
          [](StartState6D& s, const ArrayLike& v) { s.T_world_outer = ToPose(v, "T_world_outer"); }, "(4, 4)")
      .def_property(
          "T_world_inner", [](const StartState6D& s) { return FromPose(s.T_world_inner); },
          [](StartState6D& s, const ArrayLike& v) { s.T_world_inner = ToPose(v, "T_world_inner"); },
          "(4, 4): frame I (tip centre, axis +x)")
      .def(py::pickle(
          [](const StartState6D& s) { return py::make_tuple(FromPose(s.T_world_outer), FromPose(s.T_world_inner)); },
          [](const py::tuple& t) {
            CheckPickleSize(t, 2, "StartState6D");
            StartState6D s;
            s.T_world_outer = ToPose(t[0], "T_world_outer");
            s.T_world_inner = ToPose(t[1], "T_world_inner");
            return s;
          }));

  m.attr("TASK_STATE_6D_VERSION") = kTaskState6DVersion;
  m.attr("TASK_STATE_6D_SIZE") = kTaskState6DSize;
  m.def(
      "task_state_6d_layout",
      [] {
        std::vector<std::tuple<std::string, int, int>> out;
        for (const StateField& f : TaskState6DLayout()) out.emplace_back(f.name, f.offset, f.size);
        return out;
      },
      "The TaskState6D array layout: (name, offset, size) per field, the header (version, length) first.");

  py::class_<TaskState6D> state(m, "TaskState6D",
                                "Per-episode state of one 6-DOF environment (read-only from Python). One caller at a "
                                "time: step() releases the GIL while it updates the state.");
  state.def(py::init<>())
      .def_property_readonly("T_world_outer", [](const TaskState6D& s) { return FromPose(s.T_world_outer); })
      .def_readonly("steps", &TaskState6D::steps)
      .def_readonly("done", &TaskState6D::done)
      .def_property_readonly(
          "body", [](const TaskState6D& s) { return PipeBody6DofState(s.body); }, "a copy of the PipeBody6DofState")
      .def_property_readonly(
          "in_collision", [](const TaskState6D& s) { return s.last_tick.in_collision; }, "a contact at the last tick")
      .def_property_readonly("pad_contact", [](const TaskState6D& s) { return s.last_tick.pad_contact; })
      .def_property_readonly(
          "contact_points_world_m",
          [](const TaskState6D& s) {
            const auto n = static_cast<py::ssize_t>(s.last_tick.num_contacts);
            py::array_t<double> out({n, py::ssize_t{3}});
            auto w = out.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < n; ++i) {
              for (py::ssize_t j = 0; j < 3; ++j) w(i, j) = s.last_tick.contact_points_world_m[size_t(i)][j];
            }
            return out;
          },
          "the last tick's contact points (num_contacts, 3), world, m")
      .def_property_readonly("previous_normal_force_n",
                             [](const TaskState6D& s) { return FromVector3(s.previous_normal_force_n); })
      .def_property_readonly("previous_friction_force_n",
                             [](const TaskState6D& s) { return FromVector3(s.previous_friction_force_n); })
      .def_property_readonly("previous_contact_torque_n_m",
                             [](const TaskState6D& s) { return FromVector3(s.previous_contact_torque_n_m); });
  DefStateArrayMethods(state, "TaskState6D", "TASK_STATE_6D_SIZE");

  BindTask<PipeInsertion6DTask>(m, "PipeInsertion6DTask",
                                "One 6-DOF pipe-insertion environment model (immutable; the episode lives in a "
                                "TaskState6D).",
                                "PipeInsertion6DParams()",
                                "Start an episode in `state`; returns the first observation (obs_dim,) float64. "
                                "ValueError if the start is in contact or not rigid.")
      .def(
          "step",
          [](const PipeInsertion6DTask& t, TaskState6D& state, const ArrayLike& action) {
            const DoubleArray a = AsArray(action, "action", {kActionDim6D});
            py::array_t<double> obs = NewObs(t.obs_dim());
            double* p = obs.mutable_data();
            StepResult6D r;
            {
              py::gil_scoped_release release;
              t.Step(state, a.data(), p, &r);
            }
            return py::make_tuple(obs, r.reward, r.terminated, r.truncated, r);
          },
          py::arg("state"), py::arg("action"),
          "One policy step with action (6,) (force then torque, clipped to [-1, 1]); returns (obs, reward, "
          "terminated, truncated, result), result a StepResult6D. ValueError on NaN/Inf or a wrong shape (and on the "
          "body's speed guard; the state is then unchanged), RuntimeError if the episode is done.")
      .def(
          "T_world_inner",
          [](const PipeInsertion6DTask& t, const TaskState6D& state) { return FromPose(t.T_world_inner(state)); },
          py::arg("state"), "(4, 4) frame I (tip centre, axis +x) of the pipe in `state`, world.");

  BindBatch<PipeInsertion6DTask>(
      m, "BatchStepper6D", "BatchStepResult6D", "TaskState6D.to_array()'s (TASK_STATE_6D_SIZE,) array",
      "Step every environment with actions (num_envs, 6); returns a BatchStepResult6D: obs (N, D) and every "
      "StepResult6D field stacked, one row per environment, and refusals. A tick the body refuses truncates that "
      "environment's episode (tick_refused, its message in refusals; the others step on). ValueError on a wrong "
      "shape or NaN/Inf, RuntimeError naming the env if one is done (reset it first); no state changes on error.");
}

}  // namespace

void BindEnv(py::module_& m) {
  BindResult<StepResult>(m, "StepResult", "One policy step of PipeInsertionTask (read-only).");
  py::enum_<ObsMode>(m, "ObsMode", "Observation mode of the pipe-insertion task (Sec. 4).")
      .value("FORCE", ObsMode::kForce, "8: F_normal (3), F_friction (3), depth, distance")
      .value("VISUAL", ObsMode::kVisual, "258: 64 rays x [outer pipe, pad, nothing, distance], depth, distance")
      .value("POSITION", ObsMode::kPosition, "2: depth, distance");
  py::enum_<DistanceObs>(m, "DistanceObs", "How the tip's offset from the outer pipe's axis is observed.")
      .value("SCALAR", DistanceObs::kScalar, "the paper's distance from the axis (1 number, m)")
      .value("LATERAL", DistanceObs::kLateral,
             "its lateral components, the tip centre's y and z in frame O (2 numbers, m; an extension)");
  m.attr("FORCE_OBS_DIM") = kForceObsDim;
  m.attr("VISUAL_OBS_DIM") = kVisualObsDim;
  m.attr("POSITION_OBS_DIM") = kPositionObsDim;
  m.def("observation_dim", &ObservationDim, py::arg("mode"),
        py::arg_v("distance_obs", DistanceObs::kScalar, "DistanceObs.SCALAR"),
        "Observation length of an ObsMode with the distance layout `distance_obs` (one more with LATERAL).");

  // ---- reward: Eq. 11 and the task term ------------------------------------------------------
  py::class_<RewardParams>(m, "RewardParams", "Eq. 11 / task reward parameters.")
      .def(py::init<>())
      .def_readwrite("max_steps", &RewardParams::max_steps, "MaxStep, >= 1.")
      .def_readwrite("equal_tolerance_n", &RewardParams::equal_tolerance_n,
                     "Force norms within this (N) count as equal in Eq. 11, >= 0.")
      .def("validate", &RewardParams::Validate, "Raise ValueError naming the first invalid field.")
      .def(FieldPickle("RewardParams", &RewardParams::max_steps, &RewardParams::equal_tolerance_n));

  m.def(
      "eq11_reward",
      [](const RewardParams& params, const ArrayLike& normal_n, const ArrayLike& friction_n,
         const ArrayLike& previous_normal_n, const ArrayLike& previous_friction_n) {
        return ForceTrendReward(params, ToVector3(normal_n, "normal_n"), ToVector3(friction_n, "friction_n"),
                                ToVector3(previous_normal_n, "previous_normal_n"),
                                ToVector3(previous_friction_n, "previous_friction_n"));
      },
      py::arg("params"), py::arg("normal_n"), py::arg("friction_n"), py::arg("previous_normal_n"),
      py::arg("previous_friction_n"),
      "Eq. 11: +1/MaxStep if both force norms decrease, 0 if both are equal (within equal_tolerance_n), "
      "-1/MaxStep otherwise.");

  m.def(
      "task_progress_reward",
      [](const RewardParams& params, bool success) { return TaskProgressReward(params, success); }, py::arg("params"),
      py::arg("success"), "+1 on the success step, -1/MaxStep on every step before it.");

  m.def(
      "step_reward",
      [](const RewardParams& params, const ArrayLike& normal_n, const ArrayLike& friction_n,
         const ArrayLike& previous_normal_n, const ArrayLike& previous_friction_n, bool success) {
        return StepReward(params, ToVector3(normal_n, "normal_n"), ToVector3(friction_n, "friction_n"),
                          ToVector3(previous_normal_n, "previous_normal_n"),
                          ToVector3(previous_friction_n, "previous_friction_n"), success);
      },
      py::arg("params"), py::arg("normal_n"), py::arg("friction_n"), py::arg("previous_normal_n"),
      py::arg("previous_friction_n"), py::arg("success"), "eq11_reward + task_progress_reward.");

  // ---- one environment ---------------------------------------------------------------------------
  py::class_<PipeInsertionParams>(m, "PipeInsertionParams", "Parameters of the pipe-insertion task.")
      .def(py::init<>())
      .def_readwrite("dynamics", &PipeInsertionParams::dynamics, "HandleDynamicsParams")
      .def_readwrite("normal_estimator", &PipeInsertionParams::normal_estimator,
                     "Eq. 4-6 estimator of the observed normal (NormalEstimatorParams)")
      .def_readwrite("visual", &PipeInsertionParams::visual, "64-ray visual sensor (VisualSensorParams)")
      .def_readwrite("obs_mode", &PipeInsertionParams::obs_mode, "ObsMode")
      .def_readwrite("distance_obs", &PipeInsertionParams::distance_obs,
                     "DistanceObs: SCALAR (the paper's) or LATERAL (y, z in frame O)")
      .def_readwrite("decision_period_ticks", &PipeInsertionParams::decision_period_ticks,
                     "haptic ticks per policy step, >= 1")
      .def_readwrite("max_episode_steps", &PipeInsertionParams::max_episode_steps,
                     "episode limit (truncation) and the reward's MaxStep, >= 1")
      .def_readwrite("max_action_force_n", &PipeInsertionParams::max_action_force_n,
                     "force per axis for an action of 1 (N), > 0")
      .def_readwrite("reward_equal_tolerance_n", &PipeInsertionParams::reward_equal_tolerance_n,
                     "Eq. 11 'equal' tolerance (N), >= 0")
      .def("validate", &PipeInsertionParams::Validate, "Raise ValueError naming the first bad field.")
      .def(FieldPickle("PipeInsertionParams", &PipeInsertionParams::dynamics, &PipeInsertionParams::normal_estimator,
                       &PipeInsertionParams::visual, &PipeInsertionParams::obs_mode, &PipeInsertionParams::distance_obs,
                       &PipeInsertionParams::decision_period_ticks, &PipeInsertionParams::max_episode_steps,
                       &PipeInsertionParams::max_action_force_n, &PipeInsertionParams::reward_equal_tolerance_n));

  py::class_<StartState>(m, "StartState", "Episode start: outer pipe pose and inner pipe tip position (world).")
      .def(py::init(
               [](const std::optional<ArrayLike>& T_world_outer, const std::optional<ArrayLike>& inner_tip_position_m) {
                 StartState s;
                 if (T_world_outer) s.T_world_outer = ToPose(*T_world_outer, "T_world_outer");
                 if (inner_tip_position_m)
                   s.inner_tip_position_m = ToVector3(*inner_tip_position_m, "inner_tip_position_m");
                 return s;
               }),
           py::kw_only(), py::arg("T_world_outer") = py::none(), py::arg("inner_tip_position_m") = py::none(),
           "Defaults: identity outer pose, tip at (-0.2, 0.05, 0).")
      .def_property(
          "T_world_outer", [](const StartState& s) { return FromPose(s.T_world_outer); },
          [](StartState& s, const ArrayLike& v) { s.T_world_outer = ToPose(v, "T_world_outer"); }, "(4, 4)")
      .def_property(
          "inner_tip_position_m", [](const StartState& s) { return FromVector3(s.inner_tip_position_m); },
          [](StartState& s, const ArrayLike& v) { s.inner_tip_position_m = ToVector3(v, "inner_tip_position_m"); },
          "(3,), m")
      .def(py::pickle(
          [](const StartState& s) {
            return py::make_tuple(FromPose(s.T_world_outer), FromVector3(s.inner_tip_position_m));
          },
          [](const py::tuple& t) {
            CheckPickleSize(t, 2, "StartState");
            StartState s;
            s.T_world_outer = ToPose(t[0], "T_world_outer");
            s.inner_tip_position_m = ToVector3(t[1], "inner_tip_position_m");
            return s;
          }));

  // ---- state out and in (state_io.hpp) ---------------------------------------------------------------
  m.attr("TASK_STATE_VERSION") = kTaskStateVersion;
  m.attr("TASK_STATE_SIZE") = kTaskStateSize;
  m.def(
      "task_state_layout",
      [] {
        std::vector<std::tuple<std::string, int, int>> out;
        for (const StateField& f : TaskStateLayout()) out.emplace_back(f.name, f.offset, f.size);
        return out;
      },
      "The TaskState array layout: (name, offset, size) per field, the header (version, length) first.");

  py::class_<TaskState> task_state(
      m, "TaskState",
      "Per-episode state of one environment (read-only from Python). One caller at a time: "
      "step() releases the GIL while it updates the state.");
  task_state.def(py::init<>())
      .def_property_readonly("position_m", [](const TaskState& s) { return FromVector3(s.handle.position_m); })
      .def_property_readonly("velocity_m_per_s",
                             [](const TaskState& s) { return FromVector3(s.handle.velocity_m_per_s); })
      .def_property_readonly("T_world_outer", [](const TaskState& s) { return FromPose(s.T_world_outer); })
      .def_property_readonly("T_world_inner", [](const TaskState& s) { return FromPose(s.handle.T_world_inner()); })
      .def_readonly("steps", &TaskState::steps)
      .def_readonly("done", &TaskState::done)
      .def_property_readonly(
          "in_collision", [](const TaskState& s) { return s.last_tick.in_collision; }, "δ_coll at the last tick")
      .def_property_readonly("pad_contact", [](const TaskState& s) { return s.last_tick.pad_contact; })
      .def_property_readonly(
          "depth_m", [](const TaskState& s) { return s.last_tick.depth_m; }, "penetration depth at the last tick (m)")
      .def_property_readonly("contact_point_world_m",
                             [](const TaskState& s) { return FromVector3(s.last_tick.contact_point_world_m); })
      .def_property_readonly(
          "contact_force_n", [](const TaskState& s) { return FromVector3(s.last_tick.contact_force_n); },
          "contact force on the handle at the last tick (N)")
      .def_property_readonly(
          "estimated_normal", [](const TaskState& s) { return FromVector3(s.last_estimated_normal); },
          "Eq. 4-6 normal of the last step (0 without contact)")
      .def_property_readonly("previous_normal_force_n",
                             [](const TaskState& s) { return FromVector3(s.previous_normal_force_n); })
      .def_property_readonly("previous_friction_force_n",
                             [](const TaskState& s) { return FromVector3(s.previous_friction_force_n); })
      .def_readonly("last_tick", &TaskState::last_tick, "HandleTickOutput of the last tick");
  DefStateArrayMethods(task_state, "TaskState", "TASK_STATE_SIZE");

  BindTask<PipeInsertionTask>(m, "PipeInsertionTask",
                              "One pipe-insertion environment model (immutable; the episode lives in a TaskState).",
                              "PipeInsertionParams()",
                              "Start an episode in `state`; returns the first observation (obs_dim,) float64. "
                              "ValueError if the start is in contact or non-finite.")
      .def(
          "step",
          [](const PipeInsertionTask& t, TaskState& state, const ArrayLike& action) {
            const Eigen::Vector3d a = ToVector3(action, "action");
            py::array_t<double> obs = NewObs(t.obs_dim());
            double* p = obs.mutable_data();
            StepResult r;
            {
              py::gil_scoped_release release;
              t.Step(state, a.data(), p, &r);
            }
            return py::make_tuple(obs, r.reward, r.terminated, r.truncated, r);
          },
          py::arg("state"), py::arg("action"),
          "One policy step with action (3,) (clipped to [-1, 1]); returns (obs, reward, terminated, truncated, "
          "result), result a StepResult. ValueError on NaN/Inf or a wrong shape, RuntimeError if the episode is done.");

  // ---- batched stepper -----------------------------------------------------------------------------
  BindBatch<PipeInsertionTask>(
      m, "BatchStepper", "BatchStepResult", "TaskState.to_array()'s (TASK_STATE_SIZE,) array",
      "Step every environment with actions (num_envs, 3); returns a BatchStepResult: obs (N, D) and every "
      "StepResult field stacked (reward (N,), terminated, truncated, success (N,) bool, contact_ticks (N,) "
      "int32, max_depth_m (N,), normal_force_n, friction_force_n, applied_force_n (N, 3)). ValueError on a wrong "
      "shape or NaN/Inf, RuntimeError naming the env if one is done (reset it first); no state changes on error.");

  BindEnv6D(m);
}

}  // namespace hapticsim::bindings
