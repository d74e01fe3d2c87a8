// The 64-ray visual observation (Sec. 3.4.2) along a trajectory of inner-pipe poses, in one call,
// with per-observation wall-clock timings (for benchmarks and batched-vs-single tests).
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "hapticsim/collision/ray_caster.hpp"

namespace hapticsim {

// Fills out[i] with the visual observation at T_world_inner[i]; step_ns[i] (if given) with the
// nanoseconds RayCaster::SenseVisual took for it.
void RunVisual(const RayCaster& rays, const Eigen::Isometry3d& T_world_outer,
               const std::vector<Eigen::Isometry3d>& T_world_inner, const VisualSensorParams& params,
               std::vector<VisualObservation>* out, std::vector<std::int64_t>* step_ns = nullptr);

}  // namespace hapticsim
