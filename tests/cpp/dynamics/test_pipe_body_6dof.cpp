// The 6-DOF inner pipe (issue 13 §2): rigid body + RCC grip + multi-point contact wrench in one
// step. Free tracking of a commanded pose, a pipe pressed on the wall that deflects against the grip
// and rests where the contact balances it, two-point contact that tilts the pipe against the grip,
// the wrench command, the stability and tunnelling checks, determinism.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <cmath>
#include <cstring>

#include "hapticsim/dynamics/pipe_body_6dof.hpp"

namespace hapticsim {
namespace {

using hapticsim::testing::ExpectInvalid;
using hapticsim::testing::Translation;

class PipeBody6DofTest : public ::testing::Test {
 protected:
  PipeScene scene_;
  PipeBody6Dof body_{scene_};
  const Eigen::Isometry3d I_ = Eigen::Isometry3d::Identity();

  PipeStep6DofOutput Run(PipeBody6DofState& s, const HandleCommand& cmd, int ticks) const {
    PipeStep6DofOutput o;
    for (int i = 0; i < ticks; ++i) body_.Step(s, I_, cmd, &o);
    return o;
  }
};

TEST_F(PipeBody6DofTest, DefaultsAreValidAndTheMassIsTheSteelTube) {
  PipeBody6DofParams().Validate(scene_);
  EXPECT_NEAR(body_.pipe_mass().mass_kg, 10.358, 1e-3);
  const PipeBody6DofState s = body_.MakeState(Translation(-0.1, 0.0, 0.0));
  EXPECT_NEAR((body_.T_world_inner(s).matrix() - Translation(-0.1, 0.0, 0.0).matrix()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((body_.T_world_handle(s).matrix() - Translation(-0.1, 0.0, 0.0).matrix()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(s.pipe.position_m.x(), -0.1 - 0.4, 1e-15);  // the centre of mass, mid-tube
}

TEST_F(PipeBody6DofTest, FollowsACommandedPoseInFreeSpace) {
  PipeBody6DofState s = body_.MakeState(Translation(-0.2, 0.0, 0.0));
  HandleCommand cmd;
  cmd.T_world_handle = Translation(-0.195, 0.002, -0.001);
  cmd.T_world_handle.linear() = Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.0, 1.0, 1.0).normalized()).toRotationMatrix();
  const PipeStep6DofOutput o = Run(s, cmd, 3000);
  EXPECT_FALSE(o.in_collision);
  EXPECT_LT((o.T_world_inner.matrix() - cmd.T_world_handle.matrix()).norm(), 1e-7);
  EXPECT_LT(o.velocity_m_per_s.norm() + o.angular_velocity_rad_per_s.norm(), 1e-6);
  EXPECT_NEAR(o.tilt_rad, 0.02, 1e-6);
}

// The handle pushes the tip 1.5 mm laterally into the +y wall, inside the bore: the pipe stops on
// the wall; at rest the contact and the grip balance (net force and torque zero), the contact force
// is the grip's lateral spring on the deflection, and the penetration is that force over K_c.
TEST_F(PipeBody6DofTest, PressedOnTheWallRestsWhereTheContactBalancesTheGrip) {
  const double clearance = scene_.radial_clearance_m();
  PipeBody6DofState s = body_.MakeState(Translation(0.2, 0.0, 0.0));
  HandleCommand cmd;
  cmd.T_world_handle = Translation(0.2, clearance + 0.0015, 0.0);
  const PipeStep6DofOutput o = Run(s, cmd, 4000);
  ASSERT_TRUE(o.in_collision);
  EXPECT_LT(o.velocity_m_per_s.norm(), 1e-5);
  // Net force and torque on the pipe about its centre of mass (the grip's force acts at C_I).
  const Eigen::Vector3d grip_torque_com =
      o.grip_torque_n_m + (o.T_world_inner * Eigen::Vector3d::Zero() - o.centre_of_mass_world_m).cross(o.grip_force_n);
  EXPECT_LT((o.contact_force_n + o.grip_force_n).norm(), 1e-3);
  EXPECT_LT((o.contact_torque_n_m + grip_torque_com).norm(), 1e-3);
  // Contact along −y; the grip holds the pipe back by k_lateral·δ.
  const double kl = body_.params().grip.lateral_stiffness_n_per_m;
  const double kc = body_.params().contact.impedance.stiffness_n_per_m;
  EXPECT_LT(o.contact_force_n.y(), -20.0);
  EXPECT_NEAR(-o.contact_force_n.y(), -kl * o.grip_deflection_m.y(), 1e-3);
  // Series springs: the 1.5 mm command splits into δ and the penetration in the ratio K_c : k_lateral.
  const double total = 0.0015;
  EXPECT_NEAR(-o.contact_force_n.y(), total * kl * kc / (kl + kc), 0.1 * total * kl);
  EXPECT_NEAR(o.max_depth_m, -o.contact_force_n.y() / kc, 1e-4);
}

// Two-point contact: the handle, its tip 0.25 m inside, is turned about z until the pipe spans the
// bore diagonally: the tip presses one wall and the body the mouth edge on the other, the contact
// torque resists the commanded turn and the pipe's tilt stays below the handle's.
TEST_F(PipeBody6DofTest, TiltedAgainstTheWallsMakesTwoPointContactAndResists) {
  PipeBody6DofState s = body_.MakeState(Translation(0.25, 0.0, 0.0));
  HandleCommand cmd;
  const double turn = 0.06;  // 3.4 deg; free tilt in the bore before two-point contact: ~2 deg
  // Turn about the point 0.125 m inside the mouth.
  cmd.T_world_handle.linear() = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cmd.T_world_handle.translation() = Eigen::Vector3d(0.125, 0.0, 0.0) + 0.125 * cmd.T_world_handle.linear().col(0);
  const PipeStep6DofOutput o = Run(s, cmd, 4000);
  ASSERT_EQ(o.num_contacts, 2);
  const ContactPointForce& a = o.contacts[0];
  const ContactPointForce& b = o.contacts[1];
  EXPECT_LT(a.normal_world.dot(b.normal_world), -0.9);  // opposite walls
  EXPECT_LT(o.contact_torque_n_m.z(), -1.0);            // against the turn
  EXPECT_GT(o.tilt_rad, 0.02);
  EXPECT_LT(o.tilt_rad, turn - 0.005);  // the pipe tilts less than the handle: the grip bends
  EXPECT_GT(o.grip_rotation_rad.norm(), 0.005);
  EXPECT_LT(o.max_depth_m, 0.002);
}

// A pipe lying flush on the wall (tip 0.2 m inside, pressed by the grip whose centre sits mid-way
// along the 0.2 m contact line) holds an axial push below the friction cone, and slides under one
// above it. The line contact's reported point jumps between the ends of the line as the pipe rocks
// by rounding; before the point was matched across the pipe's axis only (contact_wrench.hpp), each
// jump beyond the 10 mm match radius started a new point (its stick spring released): at 0.8·μN
// the pipe crept 7 mm in this second (380 new points), and the chatter lowered the normal force.
TEST_F(PipeBody6DofTest, FlushOnTheWallHoldsAnAxialPushInsideTheFrictionCone) {
  PipeBody6DofParams p;
  p.grip.compliance_centre_x_m = -0.1;
  p.grip.axial_stiffness_n_per_m = 10.0;  // soft along the axis: friction alone holds the push
  p.grip.axial_damping_n_s_per_m = 0.0;
  const PipeBody6Dof body(scene_, p);
  const double mu = p.contact.impedance.friction_coefficient;
  for (const double ratio : {0.8, 1.3}) {
    PipeBody6DofState s = body.MakeState(Translation(0.2, 0.0, 0.0));
    HandleCommand cmd;
    cmd.T_world_handle = Translation(0.2, scene_.radial_clearance_m() + 0.0015, 0.0);
    PipeStep6DofOutput o;
    for (int i = 0; i < 2000; ++i) body.Step(s, I_, cmd, &o);
    ASSERT_EQ(o.num_contacts, 1);
    const double normal = -o.contact_force_n.y();
    EXPECT_GT(normal, 20.0);
    const double x0 = o.tip_position_world_m.x();
    cmd.external_force_n = Eigen::Vector3d(ratio * mu * normal, 0.0, 0.0);
    int onsets = 0;
    for (int i = 0; i < 1000; ++i) {
      body.Step(s, I_, cmd, &o);
      for (int k = 0; k < o.num_contacts; ++k) onsets += o.contacts[static_cast<size_t>(k)].onset ? 1 : 0;
    }
    const double moved = o.tip_position_world_m.x() - x0;
    if (ratio < 1.0) {
      EXPECT_EQ(onsets, 0);  // one point throughout: its stick spring is never released
      // Stick: the elastic give of the stick spring, ratio·μ·N / K_c (0.03 mm), and no creep.
      EXPECT_LT(std::abs(moved), 2e-4) << "crept " << moved * 1e3 << " mm";
    } else {
      EXPECT_GT(moved, 0.05) << "slid " << moved * 1e3 << " mm";  // above the cone it slides
    }
  }
}

TEST_F(PipeBody6DofTest, WrenchCommandReachesTheHandlesTerminalSpeeds) {
  const Eigen::Isometry3d far = Translation(5.0, 0.0, 0.0);  // the outer pipe out of reach
  PipeBody6DofState s = body_.MakeState(Translation(-0.5, 0.0, 0.0));
  HandleCommand cmd;
  cmd.mode = HandleCommandMode::kWrench;
  cmd.force_n = Eigen::Vector3d(20.0, 0.0, 0.0);  // along the axis: no moment on the pipe
  PipeStep6DofOutput o;
  for (int i = 0; i < 1500; ++i) body_.Step(s, far, cmd, &o);
  // Only the handle is damped to ground: terminal speed F/b_h for handle and pipe, no tilt.
  const double v = cmd.force_n.x() / body_.params().handle_damping_n_s_per_m;
  EXPECT_NEAR(s.handle.velocity_m_per_s.x(), v, 1e-4 * v);
  EXPECT_NEAR(o.velocity_m_per_s.x(), v, 1e-4 * v);
  EXPECT_LT(o.tilt_rad, 1e-12);
  // The axial grip force accelerates nothing: the pipe is dragged along at constant speed.
  EXPECT_LT(o.grip_force_n.norm(), 1e-3);
  // A torque about z: the handle and the pipe (about the compliance centre) turn together at the
  // terminal rate τ/b_r; the grip is bent by the pipe's own inertia only while they spin up.
  s = body_.MakeState(Translation(-0.5, 0.0, 0.0));
  cmd.force_n.setZero();
  cmd.torque_n_m = Eigen::Vector3d(0.0, 0.0, 0.5);
  for (int i = 0; i < 10000; ++i) body_.Step(s, far, cmd, &o);
  const double w = cmd.torque_n_m.z() / body_.params().handle_angular_damping_n_m_s_per_rad;
  EXPECT_NEAR(s.handle.angular_velocity_rad_per_s.z(), w, 1e-3 * w);
  EXPECT_NEAR(o.angular_velocity_rad_per_s.z(), w, 1e-3 * w);
}

TEST_F(PipeBody6DofTest, ValidateChecksStabilityAndTunnelling) {
  PipeBody6DofParams p;
  p.dt_s = 0.0022;  // 4.4 mm per tick at the top speed: below the wall, but unstable
  ExpectInvalid([&] { p.Validate(scene_); }, "lambda·dt² + 2·beta·dt");
  p.dt_s = 0.004;  // 8 mm per tick
  ExpectInvalid([&] { p.Validate(scene_); }, "thinner wall");
  p = PipeBody6DofParams();
  p.contact.impedance.damping_n_s_per_m = 1500.0;
  ExpectInvalid([&] { p.Validate(scene_); }, "unstable");
  p = PipeBody6DofParams();
  p.max_point_speed_m_per_s = 6.0;  // 6 mm per tick > the 5 mm inner wall
  ExpectInvalid([&] { p.Validate(scene_); }, "max_point_speed_m_per_s");
  p = PipeBody6DofParams();
  p.pipe_mass_kg = -1.0;
  ExpectInvalid([&] { p.Validate(scene_); }, "pipe_mass_kg");
  p = PipeBody6DofParams();
  p.grip.axial_stiffness_n_per_m = 0.0;
  ExpectInvalid([&] { p.Validate(scene_); }, "grip.axial_stiffness_n_per_m");
  p = PipeBody6DofParams();
  p.contact.features.max_features = 9;
  ExpectInvalid([&] { p.Validate(scene_); }, "contact.features.max_features");
  p = PipeBody6DofParams();
  p.handle_inertia_kg_m2 = 0.0;
  ExpectInvalid([&] { PipeBody6Dof(scene_, p); }, "handle_inertia_kg_m2");
}

TEST_F(PipeBody6DofTest, RefusesBadCommandsAndTooFastTicksWithTheStateUntouched) {
  PipeBody6DofState s = body_.MakeState(Translation(-0.3, 0.0, 0.0));
  const PipeBody6DofState before = s;
  PipeStep6DofOutput o;
  HandleCommand cmd;
  cmd.T_world_handle.linear() *= 1.1;
  ExpectInvalid([&] { body_.Step(s, I_, cmd, &o); }, "command.T_world_handle");
  cmd = HandleCommand();
  cmd.external_force_n.x() = NAN;
  ExpectInvalid([&] { body_.Step(s, I_, cmd, &o); }, "command.external_force_n");
  cmd = HandleCommand();
  cmd.mode = HandleCommandMode::kWrench;
  cmd.torque_n_m.z() = INFINITY;
  ExpectInvalid([&] { body_.Step(s, I_, cmd, &o); }, "command.torque_n_m");
  cmd = HandleCommand();
  cmd.mode = static_cast<HandleCommandMode>(7);
  ExpectInvalid([&] { body_.Step(s, I_, cmd, &o); }, "command.mode");
  // A pose command 5 m away: the grip's pull would exceed the speed bound in one tick.
  cmd = HandleCommand();
  cmd.T_world_handle = Translation(5.0, 0.0, 0.0);
  ExpectInvalid([&] { body_.Step(s, I_, cmd, &o); }, "max_point_speed_m_per_s");
  EXPECT_EQ(s.pipe.position_m, before.pipe.position_m);
  EXPECT_EQ(s.pipe.velocity_m_per_s, before.pipe.velocity_m_per_s);
  EXPECT_EQ(s.handle.position_m, before.handle.position_m);
}

TEST_F(PipeBody6DofTest, DeterministicBitForBit) {
  auto run = [&] {
    PipeBody6DofState s = body_.MakeState(Translation(0.1, 0.0, 0.0));
    HandleCommand cmd;
    PipeStep6DofOutput o;
    for (int i = 0; i < 400; ++i) {
      cmd.T_world_handle.linear() = Eigen::AngleAxisd(1e-4 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      cmd.T_world_handle.translation() = Eigen::Vector3d(0.1 + 1e-4 * i, 1e-5 * i, 0.0);
      body_.Step(s, I_, cmd, &o);
    }
    return o;
  };
  const PipeStep6DofOutput a = run();
  const PipeStep6DofOutput b = run();
  EXPECT_EQ(std::memcmp(a.T_world_inner.data(), b.T_world_inner.data(), sizeof(double) * 16), 0);
  EXPECT_EQ(a.contact_force_n, b.contact_force_n);
  EXPECT_EQ(a.contact_torque_n_m, b.contact_torque_n_m);
}

}  // namespace
}  // namespace hapticsim
