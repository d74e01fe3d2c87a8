// One Bind<Area> function per binding file; module.cpp calls them in dependency order.
#pragma once

#include <pybind11/pybind11.h>

namespace hapticsim::bindings {

void BindGeometry(pybind11::module_& m);   // bind_geometry.cpp
void BindCollision(pybind11::module_& m);  // bind_collision.cpp (contact query)
void BindRayCaster(pybind11::module_& m);  // bind_ray_caster.cpp (normal estimator, visual sensor)
void BindImpedance(pybind11::module_& m);  // bind_impedance.cpp (Eq. 1-3, 7-11 and the reward)
void BindTask(pybind11::module_& m);       // bind_task.cpp (the full haptic contact-force step)
void BindEnv(pybind11::module_& m);        // bind_env.cpp (handle dynamics, pipe-insertion task, batch stepper)
void BindRobot(pybind11::module_& m);      // bind_robot.cpp (Franka Panda: FK, Jacobian, IK, gravity)
void BindDci(pybind11::module_& m);        // bind_dci.cpp (the 1 kHz haptic loop of the demonstration phase)

}  // namespace hapticsim::bindings
