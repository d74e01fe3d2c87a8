#include "hapticsim/env/state_io.hpp"

#include <stdexcept>
#include <string>

namespace hapticsim {
namespace {

// The layout, declared once: v(name, field) for every field in order (State is TaskState or const TaskState).
template <typename State, typename V>
void VisitTaskState(State& s, V&& v) {
  v("handle.position_m", s.handle.position_m);
  v("handle.velocity_m_per_s", s.handle.velocity_m_per_s);
  v("handle.impedance.in_contact", s.handle.impedance.in_contact);
  v("handle.impedance.anchor_m", s.handle.impedance.anchor_m);
  v("handle.impedance.has_previous", s.handle.impedance.has_previous);
  v("handle.impedance.previous_position_m", s.handle.impedance.previous_position_m);
  v("handle.impedance.previous_displacement_m", s.handle.impedance.previous_displacement_m);
  v("handle.impedance.previous_displacement_rate_m_per_s", s.handle.impedance.previous_displacement_rate_m_per_s);
  v("T_world_outer", s.T_world_outer);
  v("steps", s.steps);
  v("done", s.done);
  v("previous_normal_force_n", s.previous_normal_force_n);
  v("previous_friction_force_n", s.previous_friction_force_n);
  v("last_tick.in_collision", s.last_tick.in_collision);
  v("last_tick.delta_mov", s.last_tick.delta_mov);
  v("last_tick.pad_contact", s.last_tick.pad_contact);
  v("last_tick.depth_m", s.last_tick.depth_m);
  v("last_tick.contact_point_world_m", s.last_tick.contact_point_world_m);
  v("last_tick.detection_normal_world", s.last_tick.detection_normal_world);
  v("last_tick.contact_force_n", s.last_tick.contact_force_n);
  v("last_estimated_normal", s.last_estimated_normal);
}

constexpr auto kVisit = [](auto& state, auto&& v) { VisitTaskState(state, v); };
const state_codec::Codec<TaskState, decltype(kVisit)> kCodec(kVisit, kTaskStateVersion, kTaskStateSize, "task state");

}  // namespace

std::vector<StateField> TaskStateLayout() { return kCodec.Layout(); }
void GetTaskState(const TaskState& state, double* out) { kCodec.Get(state, out); }
std::vector<double> GetTaskState(const TaskState& state) { return kCodec.Get(state); }

void SetTaskState(TaskState& state, const double* data, std::size_t size) {
  const TaskState next = kCodec.Read(data, size);
  if (next.steps < 0) throw std::invalid_argument("task state: steps: must be >= 0, got " + std::to_string(next.steps));
  if (next.last_tick.delta_mov != 0 && next.last_tick.delta_mov != 1) {
    throw std::invalid_argument("task state: last_tick.delta_mov: must be 0 or 1, got " +
                                std::to_string(next.last_tick.delta_mov));
  }
  state = next;
}

}  // namespace hapticsim
