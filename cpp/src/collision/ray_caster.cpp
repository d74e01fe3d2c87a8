#include "hapticsim/collision/ray_caster.hpp"

#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletCollisionCommon.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"
#include "hapticsim/common/math.hpp"

namespace hapticsim {
namespace {

constexpr double kDegToRad = kPi / 180.0;
// Golden angle π(3 − √5) of the Fibonacci spiral.
constexpr double kGoldenAngleRad = 2.39996322972865332;

// Names of the validated arguments (C strings: no std::string built per query).
constexpr const char* kNameTWorldOuter = "T_world_outer";
constexpr const char* kNameTWorldInner = "T_world_inner";
constexpr const char* kNameOrigin = "origin_world_m";
constexpr const char* kNameDirection = "direction_world";
constexpr const char* kNameMaxRange = "max_range_m";
constexpr const char* kNameContact = "contact_point_world_m";
constexpr const char* kNameApproach = "approach_direction_world";

void RequireOpenRange(const char* field, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value > lo && value < hi)) {
    throw std::invalid_argument(std::string(field) + ": must be in (" + Format(lo) + ", " + Format(hi) + "), got " +
                                Format(value));
  }
}

// Unit direction from a finite, non-zero vector, or throws naming the argument.
Eigen::Vector3d RequireDirection(const char* name, const Eigen::Vector3d& v) {
  RequireFinite(name, v);
  const double norm = v.norm();
  if (!(norm > 1e-12)) {
    throw std::invalid_argument(std::string(name) + ": must have non-zero length, got norm " + Format(norm));
  }
  return v / norm;
}

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d FromBt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

// Closest hit along one ray. Lives on the caller's stack (one per ray).
class ClosestHitCallback final : public btTriangleRaycastCallback {
 public:
  ClosestHitCallback(const btVector3& from, const btVector3& to)
      : btTriangleRaycastCallback(from, to, kF_KeepUnflippedNormal) {}

  btScalar reportHit(const btVector3& hit_normal_local, btScalar hit_fraction, int /*part_id*/,
                     int /*triangle_index*/) override {
    hit_ = true;
    normal_ = hit_normal_local;  // already normalised by processTriangle, unflipped (outward)
    return hit_fraction;         // becomes m_hitFraction: later triangles must be closer
  }

  bool hit() const { return hit_; }
  const btVector3& normal() const { return normal_; }

 private:
  bool hit_ = false;
  btVector3 normal_{0, 0, 0};
};

// A hit in frame O (no validation, unit direction).
struct LocalHit {
  RayHitType type = RayHitType::kNothing;
  double distance_m = 0.0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

// One face of the pad: a disc of radius `radius` in the plane x = `x`, triangulated in concentric rings
// (ring m of kPadRings at radius radius·m/kPadRings with max(8, ⌈n·m/kPadRings⌉) vertices; the outer ring
// has exactly the bore's n vertices at angles 2πk/n, so the disc fills the faceted bore). Consecutive
// rings are stitched by merging their vertices in angular order, which keeps the triangles compact
// (≈ 3.75 mm × 2.9 mm for the default scene, ~2k per face). A fan from the centre would give n long thin
// triangles whose bounding boxes all overlap near the axis, and Bullet's BVH walk visits many of them for
// every ray crossing the pad (DEVELOPERS.md, "Ray caster", gives the measured cost). Every triangle is wound so that
// its normal is `normal_sign`·x.
constexpr int kPadRings = 16;

void AddPadFace(double x, double radius, int n, double normal_sign, std::vector<btScalar>& vertices,
                std::vector<int>& indices) {
  const int base = static_cast<int>(vertices.size() / 3);
  auto add_vertex = [&](double r, double theta) {
    vertices.insert(vertices.end(), {x, r * std::cos(theta), r * std::sin(theta)});
  };
  auto add_triangle = [&](int a, int b, int c) {
    const int vi[3] = {a, b, c};
    Eigen::Vector3d v[3];
    for (int i = 0; i < 3; ++i) {
      v[i] = Eigen::Vector3d(vertices[3 * vi[i]], vertices[3 * vi[i] + 1], vertices[3 * vi[i] + 2]);
    }
    if ((v[1] - v[0]).cross(v[2] - v[0]).x() * normal_sign >= 0.0) {
      indices.insert(indices.end(), {a, b, c});
    } else {
      indices.insert(indices.end(), {a, c, b});
    }
  };
  add_vertex(0.0, 0.0);  // centre
  std::vector<int> ring_start = {base};
  std::vector<int> ring_count = {1};
  for (int m = 1; m <= kPadRings; ++m) {
    const int count = m == kPadRings ? n : std::max(8, (n * m + kPadRings - 1) / kPadRings);
    ring_start.push_back(static_cast<int>(vertices.size() / 3));
    ring_count.push_back(count);
    for (int k = 0; k < count; ++k) add_vertex(radius * m / kPadRings, 2.0 * kPi * k / count);
  }
  // Centre fan to ring 1.
  for (int k = 0; k < ring_count[1]; ++k) {
    add_triangle(base, ring_start[1] + k, ring_start[1] + (k + 1) % ring_count[1]);
  }
  // Stitch ring m − 1 (p vertices) to ring m (q vertices) by merging their angles.
  for (int m = 2; m <= kPadRings; ++m) {
    const int p = ring_count[m - 1], q = ring_count[m];
    auto inner = [&](int i) { return ring_start[m - 1] + i % p; };
    auto outer = [&](int j) { return ring_start[m] + j % q; };
    int i = 0, j = 0;
    while (i < p || j < q) {
      const double next_inner = static_cast<double>(i + 1) / p;  // angle / 2π
      const double next_outer = static_cast<double>(j + 1) / q;
      if (j < q && (i == p || next_outer <= next_inner)) {
        add_triangle(inner(i), outer(j), outer(j + 1));
        ++j;
      } else {
        add_triangle(inner(i), outer(j), inner(i + 1));
        ++i;
      }
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Parameter validation.
// ---------------------------------------------------------------------------------------------------
void NormalEstimatorParams::Validate() const {
  if (num_rays < 3 || num_rays > kMaxNormalRays) {
    throw std::invalid_argument("num_rays: must be in [3, " + std::to_string(kMaxNormalRays) + "], got " +
                                std::to_string(num_rays));
  }
  // The paper requires angles between the rays and the approach smaller than 45 degrees.
  RequireOpenRange("cone_half_angle_deg", cone_half_angle_deg, 0.0, 45.0);
  RequirePositive("standoff_m", standoff_m);
  RequirePositive("ray_length_m", ray_length_m);
  if (!(ray_length_m > standoff_m)) {
    throw std::invalid_argument("ray_length_m: must exceed standoff_m (" + Format(standoff_m) + " m), got " +
                                Format(ray_length_m));
  }
  if (!(std::isfinite(max_hit_normal_angle_deg) && max_hit_normal_angle_deg > 0.0 &&
        max_hit_normal_angle_deg <= 90.0)) {
    throw std::invalid_argument("max_hit_normal_angle_deg: must be in (0, 90], got " +
                                Format(max_hit_normal_angle_deg));
  }
}

void VisualSensorParams::Validate() const {
  RequireNonNegative("mount_offset_m", mount_offset_m);
  RequireOpenRange("max_polar_angle_deg", max_polar_angle_deg, 0.0, 90.0);
  RequirePositive("max_range_m", max_range_m);
}

// ---------------------------------------------------------------------------------------------------
// Eq. 4–6: least-squares plane through the ray hit points.
// ---------------------------------------------------------------------------------------------------
PlaneFit FitPlaneSvd(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3>>& points) {
  PlaneFit fit;
  const Eigen::Index n = points.rows();
  if (n == 0) return fit;

  // Eq. 4: centre of the ray-caster points, pt_ray_cen = (1/n) Σ pt_ray_i.
  fit.centroid = points.colwise().mean().transpose();
  if (n < 3) return fit;

  // Eq. 5: normalised (centred) points pt̄_ray_i = pt_ray_i − pt_ray_cen, the rows of A.
  // Accumulated directly into AᵀA = Σ p̄_i p̄_iᵀ (3 × 3), so A is never stored.
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d centred = points.row(i).transpose() - fit.centroid;
    ata.noalias() += centred * centred.transpose();
  }

  // Eq. 6: A = U S Vᵀ. AᵀA = V S² Vᵀ, so the eigenvectors of AᵀA are the right singular vectors of A
  // and its eigenvalues the squared singular values; Eigen sorts them ascending, so column 0 is the
  // right singular vector of the least singular value: the plane normal ("the last column of V").
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(ata, Eigen::ComputeEigenvectors);
  if (eig.info() != Eigen::Success) return fit;
  const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);  // ascending
  fit.singular_values = Eigen::Vector3d(std::sqrt(lambda[2]), std::sqrt(lambda[1]), std::sqrt(lambda[0]));
  fit.normal = eig.eigenvectors().col(0).normalized();
  fit.degenerate = !(fit.singular_values[0] > 0.0) || fit.singular_values[1] <= 1e-3 * fit.singular_values[0];
  return fit;
}

// ---------------------------------------------------------------------------------------------------
// Bullet ray scene.
// ---------------------------------------------------------------------------------------------------
namespace {

// One static triangle mesh with its Bullet BVH and its bounding box, in frame O.
class BvhMesh {
 public:
  BvhMesh(std::vector<btScalar> vertices, std::vector<int> indices)
      : vertices_(std::move(vertices)), indices_(std::move(indices)) {
    btIndexedMesh mesh;
    mesh.m_numTriangles = static_cast<int>(indices_.size() / 3);
    mesh.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(indices_.data());
    mesh.m_triangleIndexStride = 3 * static_cast<int>(sizeof(int));
    mesh.m_numVertices = static_cast<int>(vertices_.size() / 3);
    mesh.m_vertexBase = reinterpret_cast<const unsigned char*>(vertices_.data());
    mesh.m_vertexStride = 3 * static_cast<int>(sizeof(btScalar));
    mesh.m_indexType = PHY_INTEGER;
    mesh.m_vertexType = PHY_DOUBLE;
    mesh_interface_ = std::make_unique<btTriangleIndexVertexArray>();
    mesh_interface_->addIndexedMesh(mesh, PHY_INTEGER);
    // Quantized (16-bit) node boxes. Not only smaller: quantization rounds every box outwards, whereas
    // the unquantized BVH stores exact triangle boxes and its slab test then loses rays that pass exactly
    // through a shared edge of two facets (e.g. a visual ray whose azimuth is a facet edge's angle).
    shape_ = std::make_unique<btBvhTriangleMeshShape>(mesh_interface_.get(), /*useQuantizedAabbCompression=*/true,
                                                      /*buildBvh=*/true);
    box_min_.setConstant(std::numeric_limits<double>::infinity());
    box_max_.setConstant(-std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < vertices_.size(); i += 3) {
      const Eigen::Vector3d v(vertices_[i], vertices_[i + 1], vertices_[i + 2]);
      box_min_ = box_min_.cwiseMin(v);
      box_max_ = box_max_.cwiseMax(v);
    }
    const double pad = 1e-6 * (box_max_ - box_min_).norm() + 1e-9;
    box_min_.array() -= pad;
    box_max_.array() += pad;
  }
  BvhMesh(const BvhMesh&) = delete;
  BvhMesh& operator=(const BvhMesh&) = delete;

  int num_triangles() const { return static_cast<int>(indices_.size() / 3); }

  // Closest hit of origin + t·dir for t ∈ [0, length] (dir unit). The segment is first clipped to the
  // mesh's bounding box: rays that miss it skip Bullet, and the shorter segment's box lets the BVH walk
  // reject more nodes. On a hit sets distance (from `origin`) and outward normal and returns true.
  bool Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double length, double& distance,
            Eigen::Vector3d& normal) const {
    double t0 = 0.0;
    double t1 = length;
    if (!ClipToBox(origin, dir, t0, t1)) return false;
    const btVector3 from = ToBt(origin + t0 * dir);
    const btVector3 to = ToBt(origin + t1 * dir);
    ClosestHitCallback callback(from, to);
    // Read-only traversal despite the non-const signature (see the header).
    shape_->performRaycast(&callback, from, to);
    if (!callback.hit()) return false;
    distance = t0 + callback.m_hitFraction * (t1 - t0);
    normal = FromBt(callback.normal());
    return true;
  }

 private:
  // Clips t ∈ [t0, t1] to the bounding box (slab test). False if the segment misses it.
  bool ClipToBox(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double& t0, double& t1) const {
    for (int a = 0; a < 3; ++a) {
      if (std::abs(dir[a]) < 1e-300) {
        if (origin[a] < box_min_[a] || origin[a] > box_max_[a]) return false;
        continue;
      }
      const double inv = 1.0 / dir[a];
      double ta = (box_min_[a] - origin[a]) * inv;
      double tb = (box_max_[a] - origin[a]) * inv;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) return false;
    }
    return true;
  }

  // Vertex and index storage referenced (not copied) by the Bullet mesh interface: must outlive it.
  std::vector<btScalar> vertices_;  // x, y, z per vertex, frame O
  std::vector<int> indices_;        // 3 per triangle, counter-clockwise seen from outside
  std::unique_ptr<btTriangleIndexVertexArray> mesh_interface_;
  std::unique_ptr<btBvhTriangleMeshShape> shape_;
  Eigen::Vector3d box_min_, box_max_;  // padded axis-aligned bounds
};

// Splits a triangle mesh (frame O, axis +x) into `sectors` angular sectors around the axis by the
// angle of each triangle's centroid, one compact BvhMesh per non-empty sector.
std::vector<std::unique_ptr<BvhMesh>> SplitIntoSectors(const TriangleMesh& mesh, int sectors) {
  std::vector<std::vector<int>> members(sectors);
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d c = (mesh.vertices_m[tri[0]] + mesh.vertices_m[tri[1]] + mesh.vertices_m[tri[2]]) / 3.0;
    double angle = std::atan2(c.z(), c.y());
    if (angle < 0.0) angle += 2.0 * kPi;
    const int sector = std::min(sectors - 1, static_cast<int>(angle / (2.0 * kPi) * sectors));
    members[sector].push_back(t);
  }
  std::vector<std::unique_ptr<BvhMesh>> out;
  for (const std::vector<int>& tris : members) {
    if (tris.empty()) continue;
    std::vector<int> remap(mesh.vertices_m.size(), -1);
    std::vector<btScalar> vertices;
    std::vector<int> indices;
    for (int t : tris) {
      for (int corner = 0; corner < 3; ++corner) {
        const int v = mesh.triangles[t][corner];
        if (remap[v] < 0) {
          remap[v] = static_cast<int>(vertices.size() / 3);
          const Eigen::Vector3d& p = mesh.vertices_m[v];
          vertices.insert(vertices.end(), {p.x(), p.y(), p.z()});
        }
        indices.push_back(remap[v]);
      }
    }
    out.push_back(std::make_unique<BvhMesh>(std::move(vertices), std::move(indices)));
  }
  return out;
}

TriangleMesh MakePadMesh(const PipeSceneParams& p) {
  std::vector<btScalar> vertices;
  std::vector<int> indices;
  for (int face = 0; face < 2; ++face) {
    AddPadFace(p.pad_depth_m + face * p.pad_thickness_m, p.outer.bore_radius_m, p.ray_mesh_segments,
               face == 0 ? -1.0 : 1.0, vertices, indices);
  }
  TriangleMesh mesh;
  for (size_t i = 0; i < vertices.size(); i += 3) {
    mesh.vertices_m.emplace_back(vertices[i], vertices[i + 1], vertices[i + 2]);
  }
  for (size_t i = 0; i < indices.size(); i += 3)
    mesh.triangles.emplace_back(indices[i], indices[i + 1], indices[i + 2]);
  return mesh;
}

// The outer pipe is split into angular sectors of kFacetsPerSector facets, one BVH each: in one tree of
// the whole tube the nodes near the root bound large parts of the bore (and Bullet's centroid split
// first separates the full-length bore triangles by x, which does not separate their boxes), so rays
// inside the bore walk many nodes. Per-sector trees with tight boxes, each skipped by a slab test unless
// the ray segment enters it, walk far fewer nodes (DEVELOPERS.md, "Ray caster", gives the measurement).
constexpr int kFacetsPerSector = 16;

}  // namespace

struct RayCaster::Impl {
  struct Chunk {
    std::unique_ptr<BvhMesh> mesh;
    RayHitType type;
  };
  std::vector<Chunk> chunks;  // the pad first (one tree), then the outer pipe's sectors
  int num_pad_chunks = 0;
  int num_triangles = 0;

  explicit Impl(const PipeScene& scene) {
    const int sectors = std::max(1, scene.params().ray_mesh_segments / kFacetsPerSector);
    // The pad in one tree: splitting it into sectors gained nothing (its wedges all share the centre).
    for (auto& m : SplitIntoSectors(MakePadMesh(scene.params()), 1)) {
      chunks.push_back({std::move(m), RayHitType::kPad});
      ++num_pad_chunks;
    }
    for (auto& m : SplitIntoSectors(scene.OuterPipeMesh(), sectors)) {
      chunks.push_back({std::move(m), RayHitType::kOuterPipe});
    }
    for (const Chunk& c : chunks) num_triangles += c.mesh->num_triangles();
  }

  // Closest hit of origin + t·dir, t ∈ [0, length], in frame O (dir unit): every chunk whose box the
  // segment (shortened to the best hit so far) enters is cast. include_pad = false ignores the pad.
  LocalHit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double length, bool include_pad) const {
    LocalHit hit;
    hit.distance_m = length;
    double distance = 0.0;
    Eigen::Vector3d normal;
    for (size_t i = include_pad ? 0 : static_cast<size_t>(num_pad_chunks); i < chunks.size(); ++i) {
      if (chunks[i].mesh->Cast(origin, dir, hit.distance_m, distance, normal)) {
        hit.type = chunks[i].type;
        hit.distance_m = distance;
        hit.normal = normal;
      }
    }
    hit.point = origin + hit.distance_m * dir;
    return hit;
  }
};

RayCaster::RayCaster(const PipeScene& scene) : impl_(std::make_shared<const Impl>(scene)) {}

int RayCaster::num_triangles() const { return impl_->num_triangles; }

RayHit RayCaster::CastRay(const Eigen::Isometry3d& T_world_outer, const Eigen::Vector3d& origin_world_m,
                          const Eigen::Vector3d& direction_world, double max_range_m) const {
  RequireRigid(kNameTWorldOuter, T_world_outer);
  RequireFinite(kNameOrigin, origin_world_m);
  const Eigen::Vector3d dir_w = RequireDirection(kNameDirection, direction_world);
  RequirePositive(kNameMaxRange, max_range_m);

  const Eigen::Matrix3d R = T_world_outer.linear();
  const Eigen::Vector3d origin_o = R.transpose() * (origin_world_m - T_world_outer.translation());
  const LocalHit local = impl_->Cast(origin_o, R.transpose() * dir_w, max_range_m, /*include_pad=*/true);

  RayHit hit;
  hit.type = local.type;
  hit.distance_m = local.distance_m;
  hit.point_world_m = origin_world_m + local.distance_m * dir_w;
  hit.normal_world = R * local.normal;
  return hit;
}

NormalEstimate RayCaster::EstimateNormal(const Eigen::Isometry3d& T_world_outer,
                                         const Eigen::Vector3d& contact_point_world_m,
                                         const Eigen::Vector3d& approach_direction_world,
                                         const NormalEstimatorParams& params) const {
  params.Validate();
  RequireRigid(kNameTWorldOuter, T_world_outer);
  RequireFinite(kNameContact, contact_point_world_m);
  const Eigen::Vector3d approach_w = RequireDirection(kNameApproach, approach_direction_world);

  // Everything below in frame O.
  const Eigen::Matrix3d R = T_world_outer.linear();
  const Eigen::Vector3d contact = R.transpose() * (contact_point_world_m - T_world_outer.translation());
  const Eigen::Vector3d approach = R.transpose() * approach_w;
  const Eigen::Vector3d origin = contact - params.standoff_m * approach;
  const Eigen::Vector3d u = approach.unitOrthogonal();
  const Eigen::Vector3d v = approach.cross(u);

  // Cast n_ray rays on the spherical cap around the approach (Fibonacci pattern) and keep the valid hits.
  const int n = params.num_rays;
  const double one_minus_cos_cone = 1.0 - std::cos(params.cone_half_angle_deg * kDegToRad);
  const double min_facing_cos = std::cos(params.max_hit_normal_angle_deg * kDegToRad);
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::ColMajor, kMaxNormalRays, 3> hits(n, 3);
  int num_hits = 0;
  for (int i = 0; i < n; ++i) {
    const double cos_polar = 1.0 - one_minus_cos_cone * (i + 0.5) / n;
    const double sin_polar = std::sqrt(std::max(0.0, 1.0 - cos_polar * cos_polar));
    const double azimuth = kGoldenAngleRad * i;
    const Eigen::Vector3d dir = cos_polar * approach + sin_polar * (std::cos(azimuth) * u + std::sin(azimuth) * v);
    const LocalHit hit = impl_->Cast(origin, dir, params.ray_length_m, /*include_pad=*/false);
    if (hit.type == RayHitType::kNothing) continue;       // slipped past an edge (bore, mouth, outside)
    if (-dir.dot(hit.normal) < min_facing_cos) continue;  // back face or a surface round an edge
    hits.row(num_hits++) = hit.point.transpose();
  }

  NormalEstimate result;
  result.num_hits = num_hits;
  const PlaneFit fit = FitPlaneSvd(hits.topRows(num_hits));  // Eq. 4–6
  if (num_hits < 3 || fit.degenerate) {
    result.normal = -approach_w;
    result.centroid_m = contact_point_world_m;
    result.used_fallback = true;
    return result;
  }
  // Orientation: out of the outer pipe's surface, towards the inner pipe (against the approach).
  const Eigen::Vector3d normal_o = fit.normal.dot(approach) > 0.0 ? Eigen::Vector3d(-fit.normal) : fit.normal;
  result.normal = R * normal_o;
  result.centroid_m = T_world_outer * fit.centroid;
  result.used_fallback = false;
  return result;
}

Eigen::Matrix<double, kVisualRays, 3, Eigen::RowMajor> RayCaster::VisualRayDirections(
    const VisualSensorParams& params) {
  params.Validate();
  Eigen::Matrix<double, kVisualRays, 3, Eigen::RowMajor> dirs;
  double cos_az[kVisualAzimuths];
  double sin_az[kVisualAzimuths];
  for (int k = 0; k < kVisualAzimuths; ++k) {
    const double psi = 2.0 * kPi * k / kVisualAzimuths;
    cos_az[k] = std::cos(psi);
    sin_az[k] = std::sin(psi);
  }
  for (int j = 0; j < kVisualRings; ++j) {
    const double beta = params.max_polar_angle_deg * kDegToRad * (2 * j + 1) / (2.0 * kVisualRings);
    const double cb = std::cos(beta);
    const double sb = std::sin(beta);
    for (int k = 0; k < kVisualAzimuths; ++k) {
      dirs.row(kVisualAzimuths * j + k) = Eigen::RowVector3d(cb, sb * cos_az[k], sb * sin_az[k]);
    }
  }
  return dirs;
}

void RayCaster::SenseVisual(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                            const VisualSensorParams& params, Eigen::Ref<VisualObservation> out) const {
  params.Validate();
  RequireRigid(kNameTWorldOuter, T_world_outer);
  RequireRigid(kNameTWorldInner, T_world_inner);

  // Sensor pose in frame O: T_O_I = T_world_outer⁻¹ · T_world_inner.
  const Eigen::Matrix3d R_wo = T_world_outer.linear();
  const Eigen::Matrix3d R_oi = R_wo.transpose() * T_world_inner.linear();
  const Eigen::Vector3d p_oi = R_wo.transpose() * (T_world_inner.translation() - T_world_outer.translation());
  const Eigen::Vector3d origin = p_oi + R_oi * Eigen::Vector3d(-params.mount_offset_m, 0.0, 0.0);

  const auto dirs = VisualRayDirections(params);
  for (int r = 0; r < kVisualRays; ++r) {
    const Eigen::Vector3d dir = R_oi * dirs.row(r).transpose();
    const LocalHit hit = impl_->Cast(origin, dir, params.max_range_m, /*include_pad=*/true);
    out.row(r).setZero();
    out(r, static_cast<int>(hit.type)) = 1.0;
    out(r, 3) = hit.distance_m;
  }
}

VisualObservation RayCaster::SenseVisual(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                                         const VisualSensorParams& params) const {
  VisualObservation out;
  SenseVisual(T_world_outer, T_world_inner, params, out);
  return out;
}

}  // namespace hapticsim
