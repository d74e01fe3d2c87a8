#include "hapticsim/collision/contact_query.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/narrowphase/collision.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/math.hpp"

namespace hapticsim {
namespace {

constexpr double kTieTolerance_m = 1e-6;

// Distance from the origin to the 2-D segment a–b.
double SegmentDistanceToOrigin(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  double s = len2 > 0.0 ? -a.dot(ab) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return (a + s * ab).norm();
}

// Sum over box axes of half-extent times the length of the axis' projection onto the plane y–z
// (frame O): the radius of a disc around the box centre's (y, z) that contains the whole box.
double CrossSectionRadius(const Eigen::Matrix3d& r, const Eigen::Vector3d& h) {
  double rho = 0.0;
  for (int j = 0; j < 3; ++j) rho += h[j] * std::sqrt(r(1, j) * r(1, j) + r(2, j) * r(2, j));
  return rho;
}

// Largest distance from O's axis over the box's eight corners (exact: the distance is convex).
double MaxRadialDistance(const Eigen::Vector3d& c, const Eigen::Matrix3d& r, const Eigen::Vector3d& h) {
  double best = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d p = c;
    for (int m = 0; m < 3; ++m) p += ((corner >> m) & 1 ? h[m] : -h[m]) * r.col(m);
    best = std::max(best, p.y() * p.y() + p.z() * p.z());
  }
  return std::sqrt(best);
}

// Separating-axis overlap of two boxes along the six face normals only. Returns a negative value
// when one of these axes separates them; otherwise the smallest overlap, which bounds the pair's
// penetration depth from above (the true depth is the minimum over all 15 axes).
double FaceAxesOverlap(const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha, const Eigen::Matrix3d& rb,
                       const Eigen::Vector3d& hb, const Eigen::Vector3d& centre_offset) {
  // Box a's radial axis (column 1 for a plank) separates most non-touching pairs: test it first.
  const Eigen::Vector3d a1 = ra.col(1);
  const double quick = ha[1] + hb[0] * std::abs(a1.dot(rb.col(0))) + hb[1] * std::abs(a1.dot(rb.col(1))) +
                       hb[2] * std::abs(a1.dot(rb.col(2))) - std::abs(a1.dot(centre_offset));
  if (quick < 0.0) return quick;
  const Eigen::Matrix3d m = ra.transpose() * rb;  // m(i, j) = a_i · b_j
  const Eigen::Vector3d da = ra.transpose() * centre_offset;
  const Eigen::Vector3d db = rb.transpose() * centre_offset;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double rb_on_a = hb[0] * std::abs(m(i, 0)) + hb[1] * std::abs(m(i, 1)) + hb[2] * std::abs(m(i, 2));
    best = std::min(best, ha[i] + rb_on_a - std::abs(da[i]));
    const double ra_on_b = ha[0] * std::abs(m(0, i)) + ha[1] * std::abs(m(1, i)) + ha[2] * std::abs(m(2, i));
    best = std::min(best, hb[i] + ra_on_b - std::abs(db[i]));
    if (best < 0.0) return best;
  }
  return best;
}

double AxialExtent(const Eigen::Matrix3d& r, const Eigen::Vector3d& h) {
  return h[0] * std::abs(r(0, 0)) + h[1] * std::abs(r(0, 1)) + h[2] * std::abs(r(0, 2));
}

}  // namespace

void ContactRequest::Validate() const {
  if (max_contacts < 1 || max_contacts > 1024) {
    throw std::invalid_argument("max_contacts: must be in [1, 1024], got " + std::to_string(max_contacts));
  }
  RequireNonNegative("broad_phase_margin_m", broad_phase_margin_m);
}

void ContactResult::Clear() {
  in_collision = false;
  contacts.clear();
  max_depth_m = 0.0;
  closest_point_world_m.setZero();
  closest_normal_world = Eigen::Vector3d::UnitX();
  pad_contact = false;
  narrow_phase_pairs = 0;
}

struct ContactQuery::FclShapes {
  std::shared_ptr<fcl::Boxd> outer_box;
  std::shared_ptr<fcl::Boxd> inner_box;
  std::shared_ptr<fcl::Cylinderd> pad;
  fcl::Transform3d T_O_pad = fcl::Transform3d::Identity();
  double outer_window_rad = 0.0;  // angular half width of an outer plank seen at the bore radius
  double plank_pitch_rad = 0.0;
};

ContactQuery::ContactQuery(const PipeScene& scene) : scene_(scene), shapes_(std::make_unique<FclShapes>()) {
  const TubePlanks& outer = scene_.outer_planks();
  const TubePlanks& inner = scene_.inner_planks();
  shapes_->outer_box = std::make_shared<fcl::Boxd>(2.0 * outer.half_extents_m);
  shapes_->inner_box = std::make_shared<fcl::Boxd>(2.0 * inner.half_extents_m);
  const PipeSceneParams& p = scene_.params();
  // The pad is a disc filling the bore; FCL cylinders have their axis along z, ours is x.
  shapes_->pad = std::make_shared<fcl::Cylinderd>(p.outer.bore_radius_m, p.pad_thickness_m);
  shapes_->T_O_pad.linear() = Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  shapes_->T_O_pad.translation() = Eigen::Vector3d(p.pad_depth_m + 0.5 * p.pad_thickness_m, 0.0, 0.0);
  shapes_->plank_pitch_rad = 2.0 * kPi / outer.count();
  shapes_->outer_window_rad = std::atan2(outer.half_extents_m[2], outer.inner_apothem_m);
}

ContactQuery::~ContactQuery() = default;

ContactResult ContactQuery::Query(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                                  const ContactRequest& request) const {
  ContactResult result;
  Query(T_world_outer, T_world_inner, request, &result);
  return result;
}

void ContactQuery::Query(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                         const ContactRequest& request, ContactResult* result) const {
  if (result == nullptr) throw std::invalid_argument("result: must not be null");
  result->Clear();
  RequireRigid("T_world_outer", T_world_outer);
  RequireRigid("T_world_inner", T_world_inner);
  request.Validate();

  const PipeSceneParams& p = scene_.params();
  const TubePlanks& outer = scene_.outer_planks();
  const TubePlanks& inner = scene_.inner_planks();
  const double rb = p.outer.bore_radius_m;
  const double ro = scene_.outer_surface_radius_m();
  const double l_out = p.outer.length_m;
  const double a_o = p.inner.outer_radius_m;
  const double margin = request.broad_phase_margin_m;

  const Eigen::Isometry3d T_O_W = T_world_outer.inverse(Eigen::Isometry);
  const Eigen::Isometry3d T_O_I = T_O_W * T_world_inner;
  const Eigen::Matrix3d R = T_O_I.linear();
  const Eigen::Vector3d t = T_O_I.translation();

  // ---- Broad phase, stage 1: the whole inner pipe against the outer pipe's slab and wall band.
  const Eigen::Vector3d tip = t;
  const Eigen::Vector3d back = t - p.inner.length_m * R.col(0);
  const double disc_extent_x = a_o * std::sqrt(std::max(0.0, 1.0 - R(0, 0) * R(0, 0)));
  const double x_min = std::min(tip.x(), back.x()) - disc_extent_x;
  const double x_max = std::max(tip.x(), back.x()) + disc_extent_x;
  if (x_max < -margin || x_min > l_out + margin) return;

  bool wall_possible = true;
  {
    // Clip the axis segment to the axial stations whose cross-section can reach x in [0, L].
    const double lo = -disc_extent_x - margin;
    const double hi = l_out + disc_extent_x + margin;
    double s0 = 0.0;
    double s1 = 1.0;
    const double dx = back.x() - tip.x();
    if (std::abs(dx) > 1e-15) {
      double sa = (lo - tip.x()) / dx;
      double sb = (hi - tip.x()) / dx;
      if (sa > sb) std::swap(sa, sb);
      s0 = std::max(0.0, sa);
      s1 = std::min(1.0, sb);
    }
    const Eigen::Vector3d q0 = tip + s0 * (back - tip);
    const Eigen::Vector3d q1 = tip + s1 * (back - tip);
    const Eigen::Vector2d q0yz(q0.y(), q0.z());
    const Eigen::Vector2d q1yz(q1.y(), q1.z());
    // Every point of the inner pipe lies within a_o of its axis, so its distance from O's axis is
    // within a_o of the axis segment's (convex along the segment: extremes at the ends).
    const double r_far = std::max(q0yz.norm(), q1yz.norm());
    const double r_near = SegmentDistanceToOrigin(q0yz, q1yz);
    if (r_far + a_o < rb - margin) wall_possible = false;   // inside the bore, clear of the wall
    if (r_near - a_o > ro + margin) wall_possible = false;  // beside the pipe, clear of it
  }
  const bool pad_possible = request.check_pad && x_max >= p.pad_depth_m - margin;
  if (!wall_possible && !pad_possible) return;

  // ---- Broad phase, stage 2 (per inner plank, then per pair on the six face axes).
  const int n_outer = outer.count();
  const Eigen::Vector3d& h_in = inner.half_extents_m;
  const Eigen::Vector3d& h_out = outer.half_extents_m;
  const fcl::CollisionRequestd pad_request(1, false);
  thread_local fcl::CollisionResultd fcl_result;

  // Per-thread scratch (Query is const and may run on several threads at once).
  struct PlankEntry {
    double depth_bound_m;  // axial overlap with the outer pipe's slab: bounds every pair's depth
    int inner_plank;
    double rc;     // radial distance of the (clipped) plank centre from O's axis
    double theta;  // its angle around O's axis
    double rho;    // cross-section radius of the clipped plank
  };
  struct Candidate {
    double depth_bound_m;  // six-face-axis SAT overlap: bounds the pair's depth from above
    int outer_plank;
    int inner_plank;
  };
  thread_local std::vector<PlankEntry> planks;
  thread_local std::vector<Candidate> pairs;
  thread_local std::vector<fcl::Transform3d> T_O_inner_planks;
  planks.clear();
  pairs.clear();
  T_O_inner_planks.resize(static_cast<size_t>(inner.count()));

  // Cheap per-plank bound first: whatever its angle, a plank's cross-section lies within
  // rho_any of its centre's (y, z); only planks that pass get their full pose and exact test.
  const Eigen::Vector3d axis_O = R.col(0);
  const double axis_yz = std::sqrt(axis_O.y() * axis_O.y() + axis_O.z() * axis_O.z());
  const double rho_any = h_in[0] * axis_yz + h_in[1] + h_in[2] + margin;
  const double ex_any = h_in[0] * std::abs(axis_O.x()) + (h_in[1] + h_in[2]) * axis_yz;

  for (int k = 0; k < inner.count(); ++k) {
    const Eigen::Isometry3d& T_I_k = inner.T_pipe_plank[static_cast<size_t>(k)];
    const Eigen::Vector3d c = R * T_I_k.translation() + t;
    if (c.x() + ex_any < -margin || c.x() - ex_any > l_out + margin) continue;
    const double rc_any = std::sqrt(c.y() * c.y() + c.z() * c.z());
    const bool near_pad = pad_possible && !result->pad_contact && c.x() + ex_any >= p.pad_depth_m - margin;
    const bool near_wall = wall_possible && rc_any + rho_any >= rb && rc_any - rho_any <= ro;
    if (!near_pad && !near_wall) continue;

    fcl::Transform3d& T_O_k = T_O_inner_planks[static_cast<size_t>(k)];
    T_O_k.linear().noalias() = R * T_I_k.linear();
    T_O_k.translation() = c;
    const Eigen::Matrix3d& Rk = T_O_k.linear();
    const double ex = AxialExtent(Rk, h_in);
    if (c.x() + ex < -margin || c.x() - ex > l_out + margin) continue;

    if (near_pad && c.x() + ex >= p.pad_depth_m - margin) {
      fcl_result.clear();
      fcl::collide(shapes_->pad.get(), shapes_->T_O_pad, shapes_->inner_box.get(), T_O_k, pad_request, fcl_result);
      result->pad_contact = fcl_result.isCollision();
    }
    if (!near_wall) continue;

    // Cull on the part of the plank inside the outer pipe's slab (any overlap with an outer plank
    // lies there): clip the plank's long axis to x in [0, L], widened by its other extents.
    Eigen::Vector3d c_clip = c;
    Eigen::Vector3d h_clip = h_in;
    {
      const double gx = h_in[0] * Rk(0, 0);  // x component of the axial half generator
      const double other = h_in[1] * std::abs(Rk(0, 1)) + h_in[2] * std::abs(Rk(0, 2)) + margin;
      if (std::abs(gx) > 1e-15) {
        double sa = (-other - c.x()) / gx;
        double sb = (l_out + other - c.x()) / gx;
        if (sa > sb) std::swap(sa, sb);
        sa = std::max(-1.0, sa);
        sb = std::min(1.0, sb);
        if (sa < sb) {
          c_clip = c + 0.5 * (sa + sb) * h_in[0] * Rk.col(0);
          h_clip[0] = 0.5 * (sb - sa) * h_in[0];
        }
      }
    }
    const double rc = std::sqrt(c_clip.y() * c_clip.y() + c_clip.z() * c_clip.z());
    const double rho = CrossSectionRadius(Rk, h_clip) + margin;
    if (rc - rho > ro || rc + rho < rb) continue;
    if (MaxRadialDistance(c_clip, Rk, h_clip) < rb - margin) continue;
    // Every outer plank spans the slab x in [0, L] along O's x axis, so a pair's overlap along that
    // axis, which bounds its depth, is the overlap of the plank's x interval with [0, L].
    const double axial_overlap = std::min(c.x() + ex, l_out) - std::max(c.x() - ex, 0.0);
    planks.push_back(PlankEntry{axial_overlap, k, rc, std::atan2(c_clip.z(), c_clip.y()), rho});
  }
  if (planks.empty()) return;

  // ---- Narrow phase: branch and bound over planks, then pairs, in order of decreasing depth
  // bound. A plank is expanded into its candidate pairs (SAT on the six face axes) only when its
  // bound beats every pending pair; FCL's box-box runs on the pair with the best bound; the search
  // stops once `max_contacts` contacts at least as deep as every remaining bound are known, so the
  // kept set is exactly the deepest one and a rim-face contact spanning thirty planks costs a few
  // FCL calls.
  auto plank_less = [](const PlankEntry& a, const PlankEntry& b) {
    if (a.depth_bound_m != b.depth_bound_m) return a.depth_bound_m < b.depth_bound_m;
    return a.inner_plank > b.inner_plank;
  };
  auto pair_less = [](const Candidate& a, const Candidate& b) {
    if (a.depth_bound_m != b.depth_bound_m) return a.depth_bound_m < b.depth_bound_m;
    if (a.outer_plank != b.outer_plank) return a.outer_plank > b.outer_plank;
    return a.inner_plank > b.inner_plank;
  };
  std::make_heap(planks.begin(), planks.end(), plank_less);
  const size_t cap = static_cast<size_t>(request.max_contacts);
  std::vector<ContactPoint>& out = result->contacts;
  thread_local std::vector<double> depths;            // min-heap of the `cap` deepest depths found so far
  const fcl::CollisionRequestd fcl_request(4, true);  // box-box yields at most 4 points
  thread_local std::vector<fcl::Contactd> fcl_contacts;
  depths.clear();
  const double no_bound = -std::numeric_limits<double>::infinity();
  while (!planks.empty() || !pairs.empty()) {
    const double plank_top = planks.empty() ? no_bound : planks.front().depth_bound_m;
    const double pair_top = pairs.empty() ? no_bound : pairs.front().depth_bound_m;
    const double kth = depths.size() >= cap ? depths.front() : no_bound;
    if (std::max(plank_top, pair_top) <= kth) break;
    if (plank_top > pair_top) {
      std::pop_heap(planks.begin(), planks.end(), plank_less);
      const PlankEntry e = planks.back();
      planks.pop_back();
      const fcl::Transform3d& T_O_k = T_O_inner_planks[static_cast<size_t>(e.inner_plank)];
      int j_lo = 0;
      int j_hi = n_outer - 1;
      if (e.rc > e.rho) {
        const double half = std::asin(std::min(1.0, e.rho / e.rc)) + shapes_->outer_window_rad;
        j_lo = static_cast<int>(std::floor((e.theta - half) / shapes_->plank_pitch_rad));
        j_hi = static_cast<int>(std::ceil((e.theta + half) / shapes_->plank_pitch_rad));
        if (j_hi - j_lo + 1 >= n_outer) {
          j_lo = 0;
          j_hi = n_outer - 1;
        }
      }
      for (int jj = j_lo; jj <= j_hi; ++jj) {
        const int j = ((jj % n_outer) + n_outer) % n_outer;
        const Eigen::Isometry3d& T_O_j = outer.T_pipe_plank[static_cast<size_t>(j)];
        const double bound =
            FaceAxesOverlap(T_O_j.linear(), h_out, T_O_k.linear(), h_in, T_O_k.translation() - T_O_j.translation());
        if (bound < -margin) continue;
        pairs.push_back(Candidate{bound, j, e.inner_plank});
        std::push_heap(pairs.begin(), pairs.end(), pair_less);
      }
      continue;
    }
    std::pop_heap(pairs.begin(), pairs.end(), pair_less);
    const Candidate cand = pairs.back();
    pairs.pop_back();
    fcl_result.clear();
    ++result->narrow_phase_pairs;
    // o1 = outer plank, o2 = inner plank: FCL's normal points from o1 to o2, i.e. out of the outer
    // pipe towards the inner pipe.
    fcl::collide(shapes_->outer_box.get(), outer.T_pipe_plank[static_cast<size_t>(cand.outer_plank)],
                 shapes_->inner_box.get(), T_O_inner_planks[static_cast<size_t>(cand.inner_plank)], fcl_request,
                 fcl_result);
    if (!fcl_result.isCollision()) continue;
    fcl_contacts.clear();
    fcl_result.getContacts(fcl_contacts);
    // One contact per plank pair: FCL's box-box manifold (up to four clipped points sharing one
    // normal) is merged into its deepest depth at the centroid of the points tied with it, so a
    // face-on-face patch is one contact at its middle instead of duplicated corner points.
    double deepest = -std::numeric_limits<double>::infinity();
    for (const fcl::Contactd& fc : fcl_contacts) deepest = std::max(deepest, fc.penetration_depth);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int tied = 0;
    for (const fcl::Contactd& fc : fcl_contacts) {
      if (fc.penetration_depth >= deepest - kTieTolerance_m) {
        sum += fc.pos;
        ++tied;
      }
    }
    ContactPoint cp;
    cp.position_world_m = T_world_outer * (sum / tied);
    cp.normal_world = T_world_outer.linear() * fcl_contacts.front().normal.normalized();
    cp.depth_m = deepest;
    cp.outer_plank = cand.outer_plank;
    cp.inner_plank = cand.inner_plank;
    out.push_back(cp);
    depths.push_back(cp.depth_m);
    std::push_heap(depths.begin(), depths.end(), std::greater<double>());
    if (depths.size() > cap) {
      std::pop_heap(depths.begin(), depths.end(), std::greater<double>());
      depths.pop_back();
    }
  }

  if (out.empty()) return;
  auto deeper = [](const ContactPoint& a, const ContactPoint& b) {
    if (a.depth_m != b.depth_m) return a.depth_m > b.depth_m;
    if (a.outer_plank != b.outer_plank) return a.outer_plank < b.outer_plank;
    if (a.inner_plank != b.inner_plank) return a.inner_plank < b.inner_plank;
    return std::lexicographical_compare(a.position_world_m.data(), a.position_world_m.data() + 3,
                                        b.position_world_m.data(), b.position_world_m.data() + 3);
  };
  if (out.size() > cap) {
    std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(cap), out.end(), deeper);
    out.resize(cap);
  } else {
    std::sort(out.begin(), out.end(), deeper);
  }
  result->in_collision = true;
  result->max_depth_m = out.front().depth_m;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int tied = 0;
  for (const ContactPoint& cp : out) {
    if (cp.depth_m < result->max_depth_m - kTieTolerance_m) break;
    sum += cp.position_world_m;
    ++tied;
  }
  result->closest_point_world_m = sum / tied;
  result->closest_normal_world = out.front().normal_world;
}

}  // namespace hapticsim
