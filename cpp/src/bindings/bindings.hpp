// One Bind<Area> function per binding file; module.cpp calls them in dependency order.
#pragma once

#include <pybind11/pybind11.h>

namespace hapticsim::bindings {

void BindGeometry(pybind11::module_& m);   // bind_geometry.cpp (pipes and the scene)
void BindCollision(pybind11::module_& m);  // bind_collision.cpp (contact query, ray caster, visual sensor)
void BindImpedance(pybind11::module_& m);  // bind_impedance.cpp (Eq. 1-3, 7-10)
void BindDynamics(pybind11::module_& m);   // bind_dynamics.cpp (handle dynamics, the full haptic step)
void BindEnv(pybind11::module_& m);        // bind_env.cpp (reward Eq. 11, pipe-insertion task, batch stepper)
void BindRobot(pybind11::module_& m);      // bind_robot.cpp (Franka Panda: FK, Jacobian, IK, gravity)
void BindDci(pybind11::module_& m);        // bind_dci.cpp (the 1 kHz haptic loop of the demonstration phase)

}  // namespace hapticsim::bindings
