#include "hapticsim/env/state_io_6d.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace hapticsim {
namespace {

// A field added to the 6-DOF state must be added to the layout below (and the version bumped): these
// sizes are those of the structs the layout covers (LP64).
static_assert(sizeof(RigidBodyState) == 112, "RigidBodyState changed: update the 6-DOF state layout");
static_assert(sizeof(ContactPointState) == 232, "ContactPointState changed: update the 6-DOF state layout");
static_assert(sizeof(ContactWrenchState) == 1864, "ContactWrenchState changed: update the 6-DOF state layout");
static_assert(sizeof(PipeBody6DofState) == 2096, "PipeBody6DofState changed: update the 6-DOF state layout");

constexpr std::array<const char*, 11> kPointFields = {"tracked_m",
                                                      "point_world_m",
                                                      "point_inner_m",
                                                      "normal_world",
                                                      "force_n",
                                                      "impedance.in_contact",
                                                      "impedance.anchor_m",
                                                      "impedance.has_previous",
                                                      "impedance.previous_position_m",
                                                      "impedance.previous_displacement_m",
                                                      "impedance.previous_displacement_rate_m_per_s"};

// "body.contact.points[k].<field f>" (f = kPointFields.size() names last_tick.contact_points_world_m[k]),
// built once: the layout hands out these pointers.
const char* SlotName(int k, std::size_t f) {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (int slot = 0; slot < kMaxContactPoints; ++slot) {
      for (const char* field : kPointFields) n.push_back("body.contact.points[" + std::to_string(slot) + "]." + field);
      n.push_back("last_tick.contact_points_world_m[" + std::to_string(slot) + "]");
    }
    return n;
  }();
  return names[static_cast<std::size_t>(k) * (kPointFields.size() + 1) + f].c_str();
}

template <typename Body, typename V>
void VisitBody(const char* prefix_position, const char* prefix_orientation, const char* prefix_velocity,
               const char* prefix_angular, Body& b, V& v) {
  v(prefix_position, b.position_m);
  v(prefix_orientation, b.orientation);
  v(prefix_velocity, b.velocity_m_per_s);
  v(prefix_angular, b.angular_velocity_rad_per_s);
}

// The layout, declared once: v(name, field) for every field in order (State is TaskState6D or const).
template <typename State, typename V>
void VisitTaskState6D(State& s, V&& v) {
  VisitBody("body.pipe.position_m", "body.pipe.orientation", "body.pipe.velocity_m_per_s",
            "body.pipe.angular_velocity_rad_per_s", s.body.pipe, v);
  VisitBody("body.handle.position_m", "body.handle.orientation", "body.handle.velocity_m_per_s",
            "body.handle.angular_velocity_rad_per_s", s.body.handle, v);
  v("body.contact.count", s.body.contact.count);
  for (int k = 0; k < kMaxContactPoints; ++k) {
    auto& p = s.body.contact.points[static_cast<std::size_t>(k)];
    v(SlotName(k, 0), p.tracked_m);
    v(SlotName(k, 1), p.point_world_m);
    v(SlotName(k, 2), p.point_inner_m);
    v(SlotName(k, 3), p.normal_world);
    v(SlotName(k, 4), p.force_n);
    v(SlotName(k, 5), p.impedance.in_contact);
    v(SlotName(k, 6), p.impedance.anchor_m);
    v(SlotName(k, 7), p.impedance.has_previous);
    v(SlotName(k, 8), p.impedance.previous_position_m);
    v(SlotName(k, 9), p.impedance.previous_displacement_m);
    v(SlotName(k, 10), p.impedance.previous_displacement_rate_m_per_s);
  }
  v("T_world_outer", s.T_world_outer);
  v("steps", s.steps);
  v("done", s.done);
  v("previous_normal_force_n", s.previous_normal_force_n);
  v("previous_friction_force_n", s.previous_friction_force_n);
  v("previous_contact_torque_n_m", s.previous_contact_torque_n_m);
  v("last_tick.in_collision", s.last_tick.in_collision);
  v("last_tick.pad_contact", s.last_tick.pad_contact);
  v("last_tick.num_contacts", s.last_tick.num_contacts);
  for (int k = 0; k < kMaxContactPoints; ++k) {
    v(SlotName(k, kPointFields.size()), s.last_tick.contact_points_world_m[static_cast<std::size_t>(k)]);
  }
}

constexpr auto kVisit = [](auto& state, auto&& v) { VisitTaskState6D(state, v); };
const state_codec::Codec<TaskState6D, decltype(kVisit)> kCodec(kVisit, kTaskState6DVersion, kTaskState6DSize,
                                                               "6-DOF task state");

void RequireCount(const char* field, int value) {
  if (value < 0 || value > kMaxContactPoints) {
    throw std::invalid_argument(std::string("6-DOF task state: ") + field + ": must be in [0, " +
                                std::to_string(kMaxContactPoints) + "], got " + std::to_string(value));
  }
}

}  // namespace

std::vector<StateField> TaskState6DLayout() { return kCodec.Layout(); }
void GetTaskState(const TaskState6D& state, double* out) { kCodec.Get(state, out); }
std::vector<double> GetTaskState(const TaskState6D& state) { return kCodec.Get(state); }

void SetTaskState(TaskState6D& state, const double* data, std::size_t size) {
  const TaskState6D next = kCodec.Read(data, size);
  if (next.steps < 0) {
    throw std::invalid_argument("6-DOF task state: steps: must be >= 0, got " + std::to_string(next.steps));
  }
  RequireCount("body.contact.count", next.body.contact.count);
  RequireCount("last_tick.num_contacts", next.last_tick.num_contacts);
  state = next;
}

}  // namespace hapticsim
