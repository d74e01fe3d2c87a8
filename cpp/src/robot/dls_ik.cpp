// Damped-least-squares IK of the Panda's handle (see hapticsim/robot/dls_ik.hpp and
// PandaModel::SolveIk for the contract).
#include "hapticsim/robot/dls_ik.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <limits>

namespace hapticsim {
namespace {

using Vector7d = PandaModel::Vector7d;
using Matrix67d = PandaModel::Matrix67d;
constexpr int kDof = PandaModel::kDof;

// IK step cap (rad, Euclidean norm of dq per iteration).
constexpr double kMaxStepRad = 0.5;
// An IK run counts as stalled after this many iterations without improving its best error by this
// relative amount.
constexpr int kStallIterations = 20;
constexpr double kStallImprovement = 1e-6;
// Below this task error (position error in m + orientation error in rad) the nullspace pull is
// switched off and the last iterations are plain damped Gauss-Newton (quadratic convergence): the
// pull's second-order effect on the task would otherwise keep the error above a tight tolerance.
constexpr double kPolishThreshold = 1e-4;

// Rotation vector w with R_target = exp([w]x) R_current (world frame).
Eigen::Vector3d RotationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd aa(target * current.transpose());
  return aa.angle() * aa.axis();
}

}  // namespace

PandaModel::IkResult SolveDlsIk(const PandaModel::IkRequest& request, const PandaModel::Vector7d& lower_rad,
                                const PandaModel::Vector7d& upper_rad, const HandlePoseFn& handle_pose,
                                const HandleJacobianFn& handle_jacobian) {
  request.Validate();

  const int m = request.constrain_orientation ? 6 : 3;
  const Vector7d q_mid = 0.5 * (lower_rad + upper_rad);
  const double lambda2 = request.damping * request.damping;

  Vector7d q = request.q_seed_rad.cwiseMax(lower_rad).cwiseMin(upper_rad);
  PandaModel::IkResult best;
  double best_score = std::numeric_limits<double>::infinity();

  auto evaluate = [&](const Vector7d& qq, Eigen::VectorXd* e, double* pos_err, double* rot_err) {
    const Eigen::Isometry3d pose = handle_pose(qq);
    e->resize(m);
    e->head<3>() = request.target_position_world_m - pose.translation();
    *pos_err = e->head<3>().norm();
    *rot_err = 0.0;
    if (request.constrain_orientation) {
      e->tail<3>() = RotationError(request.target_rotation_world, pose.linear());
      *rot_err = e->tail<3>().norm();
    }
  };

  // Restart seeds, used in this order when a run stalls (a local minimum at the joint limits, e.g.
  // the elbow stretched against joint 4's upper limit).
  const Vector7d restart_seeds[2] = {q_mid, PandaModel::ReadyConfiguration()};
  int restarts_used = 0;
  double run_best = std::numeric_limits<double>::infinity();
  int stalled_iterations = 0;
  bool pull_on = request.nullspace_gain > 0.0;

  Eigen::VectorXd e;
  for (int it = 0;; ++it) {
    double pos_err = 0.0, rot_err = 0.0;
    evaluate(q, &e, &pos_err, &rot_err);
    const bool converged =
        pos_err <= request.tolerance_m && (!request.constrain_orientation || rot_err <= request.tolerance_rad);
    const double score = pos_err + rot_err;
    if (converged || score < best_score) {
      best_score = score;
      best.q_rad = q;
      best.position_error_m = pos_err;
      best.orientation_error_rad = rot_err;
      best.iterations = it;
    }
    if (converged) {
      best.success = true;
      best.restarts = restarts_used;
      return best;
    }
    if (it >= request.max_iterations) break;
    if (score < run_best * (1.0 - kStallImprovement)) {
      run_best = score;
      stalled_iterations = 0;
    } else if (++stalled_iterations >= kStallIterations) {
      // Stalled: first drop the nullspace pull (it can cycle against a joint limit), then restart.
      if (pull_on) {
        pull_on = false;
        stalled_iterations = 0;
      } else if (restarts_used < std::min(request.max_restarts, 2)) {
        q = restart_seeds[restarts_used++];
        pull_on = request.nullspace_gain > 0.0;
        run_best = std::numeric_limits<double>::infinity();
        stalled_iterations = 0;
        continue;
      }
    }

    const Matrix67d j_full = handle_jacobian(q);
    const Eigen::MatrixXd j_task = j_full.topRows(m);
    // Active set: a joint at a limit that the step would push further is frozen.
    std::array<bool, kDof> locked{};
    Vector7d dq = Vector7d::Zero();
    for (int pass = 0; pass <= kDof; ++pass) {
      Eigen::MatrixXd j = j_task;
      Vector7d pull = request.nullspace_gain * (q_mid - q);
      for (int i = 0; i < kDof; ++i) {
        if (locked[i]) {
          j.col(i).setZero();
          pull[i] = 0.0;
        }
      }
      const Eigen::MatrixXd jjt = j * j.transpose() + lambda2 * Eigen::MatrixXd::Identity(m, m);
      dq = j.transpose() * jjt.ldlt().solve(e);
      if (pull_on && score > kPolishThreshold) {
        // Exact nullspace projector of the (frozen-column) task Jacobian.
        const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeFullV);
        const Eigen::VectorXd& s = svd.singularValues();
        int rank = 0;
        while (rank < s.size() && s[rank] > 1e-9 * std::max(1.0, s[0])) ++rank;
        const Eigen::MatrixXd vr = svd.matrixV().leftCols(rank);
        dq += pull - vr * (vr.transpose() * pull);
      }
      bool new_lock = false;
      for (int i = 0; i < kDof; ++i) {
        if (locked[i]) continue;
        if ((q[i] <= lower_rad[i] && dq[i] < 0.0) || (q[i] >= upper_rad[i] && dq[i] > 0.0)) {
          locked[i] = true;
          new_lock = true;
        }
      }
      if (!new_lock) break;
    }
    for (int i = 0; i < kDof; ++i) {
      if (locked[i]) dq[i] = 0.0;
    }
    const double step = dq.norm();
    if (step > kMaxStepRad) dq *= kMaxStepRad / step;
    q = (q + dq).cwiseMax(lower_rad).cwiseMin(upper_rad);
  }
  best.success = false;
  best.iterations = request.max_iterations;
  best.restarts = restarts_used;
  return best;
}

}  // namespace hapticsim
