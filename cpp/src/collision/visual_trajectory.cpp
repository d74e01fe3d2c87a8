#include "hapticsim/collision/visual_trajectory.hpp"

#include <chrono>
#include <stdexcept>

namespace hapticsim {

void RunVisual(const RayCaster& rays, const Eigen::Isometry3d& T_world_outer,
               const std::vector<Eigen::Isometry3d>& T_world_inner, const VisualSensorParams& params,
               std::vector<VisualObservation>* out, std::vector<std::int64_t>* step_ns) {
  if (out == nullptr) throw std::invalid_argument("out: must not be null");
  params.Validate();
  out->resize(T_world_inner.size());
  if (step_ns != nullptr) step_ns->resize(T_world_inner.size());
  for (size_t i = 0; i < T_world_inner.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    rays.SenseVisual(T_world_outer, T_world_inner[i], params, (*out)[i]);
    const auto t1 = std::chrono::steady_clock::now();
    if (step_ns != nullptr) {
      (*step_ns)[i] = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    }
  }
}

}  // namespace hapticsim
