// Argument checks shared by every parameter struct and every entry point of the core.
// All failures throw std::invalid_argument with a message naming the field and its value,
// which the bindings translate into Python's ValueError.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <stdexcept>
#include <string>

namespace hapticsim {

// Throws unless `value` is finite and strictly positive: "<field>: must be > 0, got <value>".
void RequirePositive(const char* field, double value);

// Throws unless `value` is finite and >= 0.
void RequireNonNegative(const char* field, double value);

// Throws unless `value` is finite.
void RequireFiniteScalar(const char* field, double value);

// Throws unless every coefficient of `m` is finite: "<name>: non-finite value nan at (r, c)".
void RequireFinite(const char* name, const Eigen::Ref<const Eigen::MatrixXd>& m);

// Throws unless `pose` is finite and its linear part is a rotation (orthonormal, det +1,
// within 1e-6): a rigid transform.
void RequireRigid(const char* name, const Eigen::Isometry3d& pose);

// Runs params.Validate() and prefixes its message with the field path: "dynamics.mass_kg: ...".
template <typename Params>
void ValidateNested(const char* prefix, const Params& params) {
  try {
    params.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(prefix) + "." + e.what());
  }
}

// std::string overloads for composed field names (e.g. "inner." + name).
inline void RequirePositive(const std::string& field, double value) { RequirePositive(field.c_str(), value); }
inline void RequireNonNegative(const std::string& field, double value) { RequireNonNegative(field.c_str(), value); }
inline void RequireFiniteScalar(const std::string& field, double value) { RequireFiniteScalar(field.c_str(), value); }
inline void RequireFinite(const std::string& name, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  RequireFinite(name.c_str(), m);
}
inline void RequireRigid(const std::string& name, const Eigen::Isometry3d& pose) { RequireRigid(name.c_str(), pose); }

}  // namespace hapticsim
