// Damped-least-squares inverse kinematics of the Panda's handle within the joint limits: the
// algorithm documented at PandaModel::SolveIk, apart from the kinematics that it iterates on.
// PandaModel::SolveIk runs it on its Bullet model; the tests and the robot benchmark also run it on
// the hand-written reference chain (tests/cpp/robot/panda_reference.hpp) to compare the two.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <functional>

#include "hapticsim/robot/panda.hpp"

namespace hapticsim {

// The handle's world pose and its 6x7 geometric Jacobian (rows v; w) at q; q is always within the
// limits when the solver calls them.
using HandlePoseFn = std::function<Eigen::Isometry3d(const PandaModel::Vector7d& q_rad)>;
using HandleJacobianFn = std::function<PandaModel::Matrix67d(const PandaModel::Vector7d& q_rad)>;

// Validates the request (IkRequest::Validate: std::invalid_argument naming the field and value),
// then solves it within [lower_rad, upper_rad]; the restarts after a stall use the mid-range of
// these limits and PandaModel::ReadyConfiguration().
PandaModel::IkResult SolveDlsIk(const PandaModel::IkRequest& request, const PandaModel::Vector7d& lower_rad,
                                const PandaModel::Vector7d& upper_rad, const HandlePoseFn& handle_pose,
                                const HandleJacobianFn& handle_jacobian);

}  // namespace hapticsim
