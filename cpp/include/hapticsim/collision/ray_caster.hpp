// Bullet ray casting against the outer pipe and the success pad: the surface-normal estimator of
// the paper's Sec. 3.4.2 (Eq. 4–6) and the 64-ray visual sensor of Sec. 3.4.2 / Fig. 5b.
//
// Ray scene (built once, in frame O of hapticsim/geometry/pipe.hpp), static btBvhTriangleMeshShapes
// (quantized BVH) over btTriangleIndexVertexArrays of float64 vertices:
//   * the outer pipe's wall, PipeScene::OuterPipeMesh() (ray_mesh_segments facets around, vertices on
//     the true circles, so the bore surface lies between the apothem R_b·cos(π/n) and R_b: chord error
//     R_b·(1 − cos(π/n)) = 18 µm for R_b = 60 mm, n = 128), split into angular sectors of 16 facets
//     (bore, outer surface, rim and far-end faces of those facets), one tree per sector;
//   * the success pad as a thin disc: a front face at x = pad_depth_m (normal −x) and a back face at
//     x = pad_depth_m + pad_thickness_m (normal +x), each triangulated in 16 concentric rings whose outer
//     ring is the bore's own n vertices (radius R_b), so the disc fills the faceted bore exactly; its rim
//     band is omitted (it coincides with the bore wall, and no ray from outside the wall's material can
//     reach it).
//   A triangulated disc instead of a btCylinderShapeX: Bullet's ray–triangle test is exact, whereas a
//   convex shape goes through the GJK sub-simplex cast, whose hits are approximate.
//   A ray is clipped to each tree's bounding box (a slab test) and cast only into the trees it enters,
//   each up to the closest hit found so far (the pad first).
// No btCollisionWorld, no broadphase: every ray calls btBvhTriangleMeshShape::performRaycast with a
// btTriangleRaycastCallback that lives on the caller's stack. performRaycast is not declared const in
// Bullet 3.24; it reads the mesh and the BVH (btTriangleIndexVertexArray's read-only lock is a const
// no-op), and its stackless quantized traversal (btQuantizedBvh::walkStacklessQuantizedTree...) keeps
// its walk in local variables except one: it records the longest walk in Bullet's file-scope global
// `maxIterations` (a debugging statistic nothing reads). Concurrent casts therefore race on that int:
// formally a data race, harmless in effect (no result depends on it). The TSan job suppresses exactly
// that race (tests/cpp/tsan.supp). The triangle callback keeps Bullet's unflipped face normal (kF_KeepUnflippedNormal),
// i.e. the outward normal of the solid that was hit. The BVH is quantized on purpose: quantization rounds node boxes
// outwards, while the unquantized BVH stores exact triangle boxes and then misses rays that pass exactly through an
// edge shared by two facets.
//
// Immutability and sharing: a RayCaster is immutable after construction. It copies what it needs from
// the PipeScene (it keeps no reference to it), holds its Bullet data behind a shared_ptr<const …>, so
// copies are cheap and share the same BVH. Each query takes the outer pipe's pose T_world_outer (and the
// inner pipe's T_world_inner where needed) and transforms the rays into frame O; one RayCaster therefore
// serves any number of environments. All query methods are const and may be called concurrently (up to
// the Bullet statistic above).
//
// Validation: poses with RequireRigid, points and directions with RequireFinite, parameter structs with
// Validate(); every failure throws std::invalid_argument naming the field and its value (Python
// ValueError through the bindings).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>

#include "hapticsim/geometry/pipe.hpp"

namespace hapticsim {

// What a ray hit. The integer values are the one-hot columns of the visual observation.
enum class RayHitType : int { kOuterPipe = 0, kPad = 1, kNothing = 2 };

struct RayHit {
  RayHitType type = RayHitType::kNothing;
  double distance_m = 0.0;                                  // max_range_m when nothing was hit
  Eigen::Vector3d point_world_m = Eigen::Vector3d::Zero();  // origin + distance·direction
  // Outward unit normal of the solid that was hit (world frame): it faces the ray's source for a hit
  // from outside the material (normal·direction < 0). Zero when nothing was hit.
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();
};

// ---------------------------------------------------------------------------------------------------
// Surface-normal estimator (Sec. 3.4.2, Eq. 4–6).
// ---------------------------------------------------------------------------------------------------
inline constexpr int kMaxNormalRays = 64;

struct NormalEstimatorParams {
  int num_rays = 8;                        // n_ray, in [3, kMaxNormalRays]
  double cone_half_angle_deg = 40.0;       // every ray within this angle of the approach; (0, 45)
  double standoff_m = 0.004;               // ray origin = contact point − standoff·approach; > 0
  double ray_length_m = 0.012;             // rays end here (from the origin); > standoff_m
  double max_hit_normal_angle_deg = 60.0;  // reject hits whose normal is further than this from −ray
                                           // direction (back faces, surfaces round an edge); (0, 90]

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

struct NormalEstimate {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();      // unit, world frame, normal·approach < 0
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  // Eq. 4 centroid of the valid hits (world)
  int num_hits = 0;                                      // valid hits used in the fit
  bool used_fallback = false;                            // true: normal = −approach, centroid = contact
};

// Least-squares plane through a point set, Eq. 4–6 of the paper:
//   Eq. 4  centroid c = (1/n) Σ p_i;
//   Eq. 5  centred points p̄_i = p_i − c, the rows of A (n × 3);
//   Eq. 6  A = U S Vᵀ; the normal is the right singular vector of the least singular value.
// Eq. 6 is evaluated as the symmetric eigen-decomposition of the 3 × 3 matrix AᵀA = V S² Vᵀ
// (Eigen::SelfAdjointEigenSolver<Matrix3d>, iterative, allocation-free): the same V and S, about 5×
// cheaper than JacobiSVD of the n × 3 matrix and with no heap allocation. Squaring the singular values
// costs no useful accuracy here: the points span millimetres, so σ₁² ≈ 1e-6 m² and the round-off
// ε·σ₁² ≈ 1e-22 m² is far below the gap σ₂² − σ₃² that fixes the normal (tests check it against JacobiSVD).
struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, sign arbitrary
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();  // σ₁ ≥ σ₂ ≥ σ₃ of A
  // Fewer than 3 points, or the points (nearly) collinear or coincident: σ₂ ≤ 1e-3·σ₁. The normal is
  // then meaningless.
  bool degenerate = true;
};
PlaneFit FitPlaneSvd(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& points);

// ---------------------------------------------------------------------------------------------------
// Visual sensor (Sec. 3.4.2, Fig. 5b): 64 rays from a sensor on the inner pipe's axis.
// ---------------------------------------------------------------------------------------------------
inline constexpr int kVisualRings = 4;
inline constexpr int kVisualAzimuths = 16;
inline constexpr int kVisualRays = kVisualRings * kVisualAzimuths;  // 64
using VisualObservation = Eigen::Matrix<double, kVisualRays, 4, Eigen::RowMajor>;

// Ray arrangement, in frame I: origin s = (−mount_offset_m, 0, 0) (on the axis, mount_offset_m behind
// the tip), row r = kVisualAzimuths·j + k for ring j = 0..3 (innermost first) and azimuth k = 0..15:
//   polar angle   β_j = max_polar_angle_deg · (2j + 1) / 8     (the centres of 4 equal bands: 3.75°,
//                                                              11.25°, 18.75°, 26.25° by default)
//   azimuth       ψ_k = 2π k / 16                              (ψ = 0 along +y of I, 90° along +z)
//   direction     d_jk = (cos β_j, sin β_j cos ψ_k, sin β_j sin ψ_k)   (+x of I faces the outer pipe)
// With the default 30° and the default scene, a coaxial sensor 0.1–0.3 m in front of the mouth sees the
// pad through the bore with ring 0 and the bore wall / rim with the outer rings. The inner pipe itself is
// not in the ray scene. Output row r: [hit outer pipe, hit pad, hit nothing, distance_m] — a one-hot of
// RayHitType in columns 0–2 and the hit distance from s in metres (max_range_m when nothing is hit).
// (Unity ML-Agents' RayPerceptionSensor reports the distance as a fraction of the ray length instead;
// divide column 3 by max_range_m for that.)
struct VisualSensorParams {
  double mount_offset_m = 0.0;        // sensor behind the tip along −x of I; >= 0
  double max_polar_angle_deg = 30.0;  // outer band edge; (0, 90)
  double max_range_m = 1.5;           // ray length; > 0

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

class RayCaster {
 public:
  explicit RayCaster(const PipeScene& scene);

  // Closest hit on the outer pipe or the pad along origin + t·direction, t ∈ [0, max_range_m].
  // direction_world need not be unit (non-zero, finite); max_range_m > 0.
  RayHit CastRay(const Eigen::Isometry3d& T_world_outer, const Eigen::Vector3d& origin_world_m,
                 const Eigen::Vector3d& direction_world, double max_range_m) const;

  // Eq. 4–6 surface normal of the outer pipe at a contact point. approach_direction_world is the unit
  // direction "x^t → pt_closest" of the paper: from the inner pipe into the outer pipe's surface (pass
  // minus the FCL contact normal); it is normalised here (non-zero, finite). num_rays rays start at
  // contact − standoff_m·approach (outside the material for contacts up to standoff_m deep) in a
  // Fibonacci (golden-angle) pattern on the spherical cap of half-angle cone_half_angle_deg around the
  // approach: ray i at polar angle acos(1 − (1 − cos α)(i + ½)/n) and azimuth i·137.5° (deterministic,
  // equal cap area per ray). Only the outer pipe's wall counts (the pad is a success sensor, not a
  // contact surface); a ray is dropped when it hits nothing within ray_length_m or its hit normal is
  // more than max_hit_normal_angle_deg from the direction back to the source. The fitted normal is
  // oriented out of the outer pipe's surface towards the inner pipe (normal·approach < 0). Fewer than
  // 3 valid hits, or degenerate hits (PlaneFit::degenerate): normal = −approach, centroid = contact,
  // used_fallback = true.
  NormalEstimate EstimateNormal(const Eigen::Isometry3d& T_world_outer, const Eigen::Vector3d& contact_point_world_m,
                                const Eigen::Vector3d& approach_direction_world,
                                const NormalEstimatorParams& params = NormalEstimatorParams()) const;

  // The 64 × 4 visual observation (arrangement above) written into `out`.
  void SenseVisual(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                   const VisualSensorParams& params, Eigen::Ref<VisualObservation> out) const;
  VisualObservation SenseVisual(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                                const VisualSensorParams& params = VisualSensorParams()) const;

  // Unit ray directions of the visual sensor in frame I, row r as documented above.
  static Eigen::Matrix<double, kVisualRays, 3, Eigen::RowMajor> VisualRayDirections(const VisualSensorParams& params);

  int num_triangles() const;  // outer pipe + pad, for diagnostics

  struct Impl;  // Bullet data; defined in ray_caster.cpp

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace hapticsim
