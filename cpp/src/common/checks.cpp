#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"

#include <cmath>
#include <stdexcept>

namespace hapticsim {
void RequirePositive(const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(field) + ": must be > 0, got " + Format(value));
  }
}

void RequireNonNegative(const char* field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw std::invalid_argument(std::string(field) + ": must be >= 0, got " + Format(value));
  }
}

void RequireFiniteScalar(const char* field, double value) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(std::string(field) + ": must be finite, got " + Format(value));
  }
}

void RequireFinite(const char* name, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    for (Eigen::Index r = 0; r < m.rows(); ++r) {
      if (!std::isfinite(m(r, c))) {
        throw std::invalid_argument(std::string(name) + ": non-finite value " + Format(m(r, c)) + " at (" +
                                    std::to_string(r) + ", " + std::to_string(c) + ")");
      }
    }
  }
}

void RequireRigid(const char* name, const Eigen::Isometry3d& pose) {
  RequireFinite(name, pose.matrix());
  const Eigen::Matrix3d r = pose.linear();
  const double orth_err = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = r.determinant();
  if (orth_err > 1e-6 || std::abs(det - 1.0) > 1e-6) {
    throw std::invalid_argument(std::string(name) + ": rotation part is not a rotation matrix (|RᵀR − I| = " +
                                Format(orth_err) + ", det = " + Format(det) + ")");
  }
  const Eigen::RowVector4d last = pose.matrix().row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
    throw std::invalid_argument(std::string(name) + ": last row must be [0, 0, 0, 1]");
  }
}

}  // namespace hapticsim
