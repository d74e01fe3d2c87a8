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
#include <utility>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/math.hpp"

namespace hapticsim {
namespace {

constexpr double kTieTolerance_m = 1e-6;
// A face-axis overlap below minus this proves a plank pair separated whichever order the axis'
// terms are summed in (their rounding is ~1e-17 m for planks of a metre or less).
constexpr double kProvenSeparation_m = 1e-12;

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

// Plank box axes (TubePlanks): 0 axial, 1 radial, 2 tangential. The axial and radial faces of a
// plank are surfaces of its tube (bore or outer surface, mouth rim or end face); its two tangential
// side faces are not: each is glued to the neighbouring plank inside the wall.
constexpr int kAxial = 0;
constexpr int kTangential = 2;

// Separating-axis overlap of two planks along the six face normals. Returns a negative value when one
// of these axes separates them; otherwise the smallest overlap over the tube-surface faces (axial and
// radial of either plank), which bounds TubePairAxis's depth from above, and in *best_axis the face
// that gave it (0-2: a's axis, 3-5: b's axis 0-2). The side faces only cull: their overlap bounds the
// boxes' own least penetration, not the depth reported here.
__attribute__((always_inline)) inline double FaceAxesOverlap(const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha,
                                                             const Eigen::Matrix3d& rb, const Eigen::Vector3d& hb,
                                                             const Eigen::Vector3d& centre_offset, int* best_axis) {
  // Box a's radial axis (column 1 for a plank) separates most non-touching pairs: test it first.
  const Eigen::Vector3d a1 = ra.col(1);
  const double quick = ha[1] + hb[0] * std::abs(a1.dot(rb.col(0))) + hb[1] * std::abs(a1.dot(rb.col(1))) +
                       hb[2] * std::abs(a1.dot(rb.col(2))) - std::abs(a1.dot(centre_offset));
  if (quick < 0.0) return quick;
  Eigen::Matrix3d m;  // m(i, j) = a_i · b_j
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) m(i, j) = ra.col(i).dot(rb.col(j));
  }
  const Eigen::Vector3d da = ra.transpose() * centre_offset;
  const Eigen::Vector3d db = rb.transpose() * centre_offset;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double rb_on_a = hb[0] * std::abs(m(i, 0)) + hb[1] * std::abs(m(i, 1)) + hb[2] * std::abs(m(i, 2));
    const double over_a = ha[i] + rb_on_a - std::abs(da[i]);
    const double ra_on_b = ha[0] * std::abs(m(0, i)) + ha[1] * std::abs(m(1, i)) + ha[2] * std::abs(m(2, i));
    const double over_b = hb[i] + ra_on_b - std::abs(db[i]);
    if (over_a < 0.0) return over_a;
    if (over_b < 0.0) return over_b;
    if (i == kTangential) continue;
    if (over_a < best) {
      best = over_a;
      *best_axis = i;
    }
    if (over_b < best) {
      best = over_b;
      *best_axis = 3 + i;
    }
  }
  return best;
}

// The least penetration of a plank pair over the axes that are surface normals of the tubes.
//
// Why not FCL's box-box (fcl::collide on two fcl::Boxd, which this query used before): that routine
// (ODE's dBoxBox) minimises over all 15 axes of the two boxes but lets an edge-edge axis win only
// when its overlap is below 1/1.05 of the best face axis, and a box's faces include the plank's two
// side faces, which are internal to the tube. With a tilted inner pipe a plank pair one pitch apart
// then reported a side-face normal (85-89 deg from the wall: issue 13) although the mouth rim edge
// crossing the inner plank's surface was 3 % shallower. Here depth and normal are the exact minimum
// over the axes that belong to the tube surfaces: the axial and radial faces of either plank and the
// edge pairs tangential x tangential (mouth rim against tip rim), tangential x axial and axial x
// tangential (a rim edge against the other tube's surface line). Side faces, radial edges (on side
// faces) and axial x axial (two facet corner lines, whose cross product is tangential for nearly
// parallel pipes) only detect separation. For planks with parallel axes (the translating 3-DOF pipe)
// every edge axis repeats a face axis, so the result is the best tube-surface face axis
// (ParallelPairAxis). The contact point is computed for that axis (FaceContactPoint,
// EdgeContactPoint, the clipping FCL's routine does for its own axis), so point and normal agree.
struct PairAxis {
  bool separated = true;
  double depth_m = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit, from plank a towards plank b
  int face_of = -1;  // 0: face `axis_a` of a, 1: face `axis_b` of b, 2: edge a_{axis_a} x b_{axis_b}
  int axis_a = -1;
  int axis_b = -1;
};

PairAxis TubePairAxis(const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha, const Eigen::Matrix3d& rb,
                      const Eigen::Vector3d& hb, const Eigen::Vector3d& d) {
  // Every axis' overlap from m(i, j) = |a_i · b_j| and the centre offset in both frames (the classical
  // separating-axis form for boxes, Gottschalk, Lin & Manocha 1996): for a face axis a_i the boxes'
  // projections are ha_i and Σ_k hb_k·m(i, k); for an edge axis a_i × b_j, |(a_i × b_j)·a_k| is
  // m(i'', j) for the axis k = i' (and so on), so only the cross product's length and its
  // projection of d need the vectors. The same overlaps as projecting on the unit axes, to rounding.
  Eigen::Matrix3d m;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) m(i, j) = std::abs(ra.col(i).dot(rb.col(j)));
  }
  const Eigen::Vector3d da = ra.transpose() * d;
  const Eigen::Vector3d db = rb.transpose() * d;
  PairAxis best;
  best.depth_m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double o = ha[i] + hb[0] * m(i, 0) + hb[1] * m(i, 1) + hb[2] * m(i, 2) - std::abs(da[i]);
    if (o < 0.0) return PairAxis();
    if (i != kTangential && o < best.depth_m) {
      best.depth_m = o;
      best.normal = ra.col(i);
      best.face_of = 0;
      best.axis_a = i;
      best.axis_b = -1;
    }
  }
  for (int j = 0; j < 3; ++j) {
    const double o = hb[j] + ha[0] * m(0, j) + ha[1] * m(1, j) + ha[2] * m(2, j) - std::abs(db[j]);
    if (o < 0.0) return PairAxis();
    if (j != kTangential && o < best.depth_m) {
      best.depth_m = o;
      best.normal = rb.col(j);
      best.face_of = 1;
      best.axis_a = -1;
      best.axis_b = j;
    }
  }
  // An edge axis must beat the best face axis by more than this to count, so an edge axis that
  // nearly repeats a face axis never turns a face contact into an edge contact.
  constexpr double kEdgeMargin_m = 1e-12;
  constexpr double kMinCrossNorm = 1e-6;  // near-parallel edges: the face axes decide
  // Parallel planks: every edge axis repeats a face axis (or vanishes), so the faces decide.
  const bool parallel = m(kAxial, kAxial) >= 1.0 - 1e-15;
  for (int i = 0; i < 3 && !parallel; ++i) {
    const int i1 = (i + 1) % 3;
    const int i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d c = ra.col(i).cross(rb.col(j));
      const int j1 = (j + 1) % 3;
      const int j2 = (j + 2) % 3;
      // The overlap along c/len, times len.
      const double scaled =
          ha[i1] * m(i2, j) + ha[i2] * m(i1, j) + hb[j1] * m(i, j2) + hb[j2] * m(i, j1) - std::abs(c.dot(d));
      const bool tube_edge = (i == kTangential && j != 1) || (j == kTangential && i == kAxial);
      // An overlapping non-tube edge axis proves nothing and gives no depth: its length is not needed.
      if (!tube_edge && !(scaled < 0.0)) continue;
      const double len = c.norm();
      if (len < kMinCrossNorm) continue;
      if (scaled < 0.0) return PairAxis();
      const double o = scaled / len;
      if (o < best.depth_m - kEdgeMargin_m) {
        best.depth_m = o;
        best.normal = c / len;
        best.face_of = 2;
        best.axis_a = i;
        best.axis_b = j;
      }
    }
  }
  if (best.normal.dot(d) < 0.0) best.normal = -best.normal;
  best.separated = false;
  return best;
}

// TubePairAxis for planks with parallel axes, from FaceAxesOverlap's result (exactly the faces'
// answer: every edge axis of parallel planks repeats a face axis or vanishes).
PairAxis ParallelPairAxis(const Eigen::Matrix3d& ra, const Eigen::Matrix3d& rb, const Eigen::Vector3d& d,
                          double face_overlap_m, int face_axis) {
  PairAxis axis;
  if (face_overlap_m < 0.0) return axis;
  axis.separated = false;
  axis.depth_m = face_overlap_m;
  axis.face_of = face_axis / 3;
  axis.axis_a = face_axis < 3 ? face_axis : -1;
  axis.axis_b = face_axis < 3 ? -1 : face_axis - 3;
  axis.normal = face_axis < 3 ? ra.col(face_axis) : rb.col(face_axis - 3);
  if (axis.normal.dot(d) < 0.0) axis.normal = -axis.normal;
  return axis;
}

// Edge-edge contact of a PairAxis (face_of == 2): the point midway between the closest points of
// the two supporting edges (each clamped to its edge).
Eigen::Vector3d EdgeContactPoint(const Eigen::Vector3d& ca, const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha,
                                 const Eigen::Vector3d& cb, const Eigen::Matrix3d& rb, const Eigen::Vector3d& hb,
                                 const PairAxis& axis) {
  Eigen::Vector3d pa = ca;  // centre of a's edge furthest along the normal
  Eigen::Vector3d pb = cb;  // centre of b's edge furthest against it
  for (int k = 0; k < 3; ++k) {
    if (k != axis.axis_a) pa += (ra.col(k).dot(axis.normal) > 0.0 ? ha[k] : -ha[k]) * ra.col(k);
    if (k != axis.axis_b) pb -= (rb.col(k).dot(axis.normal) > 0.0 ? hb[k] : -hb[k]) * rb.col(k);
  }
  const Eigen::Vector3d ua = ra.col(axis.axis_a);
  const Eigen::Vector3d ub = rb.col(axis.axis_b);
  const Eigen::Vector3d w = pb - pa;
  const double uu = ua.dot(ub);
  const double det = 1.0 - uu * uu;
  double s = 0.0;
  double t = 0.0;
  if (det > 1e-12) {
    s = (ua.dot(w) - uu * ub.dot(w)) / det;
    t = (uu * ua.dot(w) - ub.dot(w)) / det;
  }
  s = std::clamp(s, -ha[axis.axis_a], ha[axis.axis_a]);
  t = std::clamp(t, -hb[axis.axis_b], hb[axis.axis_b]);
  return 0.5 * (pa + s * ua + pb + t * ub);
}

// Face contact of a PairAxis (face_of 0 or 1): the incident face of the other plank (the one most
// opposed to the reference face) clipped to the reference face's rectangle; among the clipped points
// that penetrate, those tied with the deepest, each moved halfway towards the reference face, are
// averaged (one contact per pair, a face-on-face patch at its middle). Returns false if nothing
// penetrates.
bool FaceContactPoint(const Eigen::Vector3d& ca, const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha,
                      const Eigen::Vector3d& cb, const Eigen::Matrix3d& rb, const Eigen::Vector3d& hb,
                      const PairAxis& axis, Eigen::Vector3d* point) {
  const bool ref_is_a = axis.face_of == 0;
  const Eigen::Vector3d& cr = ref_is_a ? ca : cb;
  const Eigen::Matrix3d& rr = ref_is_a ? ra : rb;
  const Eigen::Vector3d& hr = ref_is_a ? ha : hb;
  const Eigen::Vector3d& ci = ref_is_a ? cb : ca;
  const Eigen::Matrix3d& ri = ref_is_a ? rb : ra;
  const Eigen::Vector3d& hi = ref_is_a ? hb : ha;
  const int f = ref_is_a ? axis.axis_a : axis.axis_b;
  const Eigen::Vector3d m = ref_is_a ? axis.normal : Eigen::Vector3d(-axis.normal);  // out of the reference face
  int k = 0;  // incident face: the other plank's face most opposed to m
  for (int j = 1; j < 3; ++j) {
    if (std::abs(ri.col(j).dot(m)) > std::abs(ri.col(k).dot(m))) k = j;
  }
  const int k1 = (k + 1) % 3;
  const int k2 = (k + 2) % 3;
  const Eigen::Vector3d fc = ci - (ri.col(k).dot(m) > 0.0 ? hi[k] : -hi[k]) * ri.col(k);
  constexpr int kMaxPoints = 8;
  Eigen::Vector3d buffers[2][kMaxPoints];
  Eigen::Vector3d* poly = buffers[0];
  Eigen::Vector3d* next = buffers[1];
  double g[kMaxPoints];  // the current plane's g(poly[v]), each vertex evaluated once
  int n = 4;
  poly[0] = fc + hi[k1] * ri.col(k1) + hi[k2] * ri.col(k2);
  poly[1] = fc - hi[k1] * ri.col(k1) + hi[k2] * ri.col(k2);
  poly[2] = fc - hi[k1] * ri.col(k1) - hi[k2] * ri.col(k2);
  poly[3] = fc + hi[k1] * ri.col(k1) - hi[k2] * ri.col(k2);
  // Sutherland-Hodgman against the four side planes of the reference face: |u·(p − cr)| <= hr,
  // g(p) = u·(p − cr) − hr <= 0 inside. A plane with every vertex strictly inside keeps the
  // polygon as it is (no vertex dropped, no edge crossing), so it is skipped.
  for (int e = 0; e < 3 && n > 0; ++e) {
    if (e == f) continue;
    for (int side = -1; side <= 1; side += 2) {
      const Eigen::Vector3d u = side * rr.col(e);
      bool inside = true;
      for (int v = 0; v < n; ++v) {
        g[v] = u.dot(poly[v] - cr) - hr[e];
        inside = inside && g[v] < 0.0;
      }
      if (inside) continue;
      int out = 0;
      for (int v = 0; v < n; ++v) {
        const int w = v + 1 == n ? 0 : v + 1;
        const double gp = g[v];
        const double gq = g[w];
        if (gp <= 0.0 && out < kMaxPoints) next[out++] = poly[v];
        if ((gp < 0.0) != (gq < 0.0) && gp != gq && out < kMaxPoints) {
          next[out++] = poly[v] + (gp / (gp - gq)) * (poly[w] - poly[v]);
        }
      }
      n = out;
      std::swap(poly, next);
    }
  }
  const double s_ref = m.dot(cr) + hr[f];
  double dep[kMaxPoints];  // each clipped vertex' penetration below the reference face
  double deepest = -std::numeric_limits<double>::infinity();
  for (int v = 0; v < n; ++v) {
    dep[v] = s_ref - m.dot(poly[v]);
    deepest = std::max(deepest, dep[v]);
  }
  if (!(deepest >= 0.0)) {
    // Nothing of the incident face lies over the reference face (a corner of the other plank pokes
    // in beside it): that plank's deepest corner, moved halfway towards the reference face.
    Eigen::Vector3d corner = ci;
    for (int j = 0; j < 3; ++j) corner -= (ri.col(j).dot(m) > 0.0 ? hi[j] : -hi[j]) * ri.col(j);
    const double corner_dep = s_ref - m.dot(corner);
    if (!(corner_dep >= 0.0)) return false;
    *point = corner + 0.5 * corner_dep * m;
    return true;
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int tied = 0;
  for (int v = 0; v < n; ++v) {
    if (dep[v] >= deepest - kTieTolerance_m) {
      sum += poly[v] + 0.5 * dep[v] * m;
      ++tied;
    }
  }
  *point = sum / tied;
  return true;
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
  std::shared_ptr<fcl::Boxd> inner_box;  // an inner plank, for the pad test
  std::shared_ptr<fcl::Cylinderd> pad;
  fcl::Transform3d T_O_pad = fcl::Transform3d::Identity();
  double outer_window_rad = 0.0;  // angular half width of an outer plank seen at the bore radius
  double plank_pitch_rad = 0.0;
  // The outer planks' rotations and centres in frame O as plain matrices: the pair tests take
  // Matrix3d, and an Isometry's linear() block would be copied into a temporary at every call.
  std::vector<Eigen::Matrix3d> outer_rotations;
  std::vector<Eigen::Vector3d> outer_centres;
};

ContactQuery::ContactQuery(const PipeScene& scene) : scene_(scene), shapes_(std::make_unique<FclShapes>()) {
  const TubePlanks& outer = scene_.outer_planks();
  const TubePlanks& inner = scene_.inner_planks();
  shapes_->inner_box = std::make_shared<fcl::Boxd>(2.0 * inner.half_extents_m);
  const PipeSceneParams& p = scene_.params();
  // The pad is a disc filling the bore; FCL cylinders have their axis along z, ours is x.
  shapes_->pad = std::make_shared<fcl::Cylinderd>(p.outer.bore_radius_m, p.pad_thickness_m);
  shapes_->T_O_pad.linear() = Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  shapes_->T_O_pad.translation() = Eigen::Vector3d(p.pad_depth_m + 0.5 * p.pad_thickness_m, 0.0, 0.0);
  shapes_->plank_pitch_rad = 2.0 * kPi / outer.count();
  shapes_->outer_window_rad = std::atan2(outer.half_extents_m[2], outer.inner_apothem_m);
  for (const Eigen::Isometry3d& T : outer.T_pipe_plank) {
    shapes_->outer_rotations.push_back(T.linear());
    shapes_->outer_centres.push_back(T.translation());
  }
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
    int face_axis;  // FaceAxesOverlap's best_axis
  };
  thread_local std::vector<PlankEntry> planks;
  thread_local std::vector<Candidate> pairs;
  thread_local std::vector<Eigen::Matrix3d> inner_rotations;  // of the planks that reach the stage-2 tests
  thread_local std::vector<Eigen::Vector3d> inner_centres;
  planks.clear();
  pairs.clear();
  const size_t cap = static_cast<size_t>(request.max_contacts);
  double window_pairs = 0.0;  // bounds Σ window widths, so the number of candidate pairs
  inner_rotations.resize(static_cast<size_t>(inner.count()));
  inner_centres.resize(static_cast<size_t>(inner.count()));

  // Cheap per-plank bound first: whatever its angle, a plank's cross-section lies within
  // rho_any of its centre's (y, z); only planks that pass get their full pose and exact test.
  const Eigen::Vector3d axis_O = R.col(0);
  const bool parallel = std::abs(axis_O.x()) >= 1.0 - 1e-15;  // every plank pair has parallel axes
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

    Eigen::Matrix3d& Rk = inner_rotations[static_cast<size_t>(k)];
    Rk.noalias() = R * T_I_k.linear();
    inner_centres[static_cast<size_t>(k)] = c;
    const double ex = AxialExtent(Rk, h_in);
    if (c.x() + ex < -margin || c.x() - ex > l_out + margin) continue;

    if (near_pad && c.x() + ex >= p.pad_depth_m - margin) {
      fcl_result.clear();
      fcl::Transform3d T_O_k = fcl::Transform3d::Identity();
      T_O_k.linear() = Rk;
      T_O_k.translation() = c;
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
    // An upper bound on its candidate pairs (the window below with asin x <= x·π/2 on [0, 1]),
    // summed only while it stays below the cap (a small cap takes the branch and bound anyway).
    if (window_pairs < static_cast<double>(cap)) {
      const double width =
          rc > rho
              ? 2.0 * (0.5 * kPi * std::min(1.0, rho / rc) + shapes_->outer_window_rad) / shapes_->plank_pitch_rad + 3.0
              : n_outer;
      window_pairs += std::min(width, static_cast<double>(n_outer));
    }
    planks.push_back(PlankEntry{axial_overlap, k, rc, std::atan2(c_clip.z(), c_clip.y()), rho});
  }
  if (planks.empty()) return;

  // ---- Narrow phase: branch and bound over planks, then pairs, in order of decreasing depth
  // bound. A plank is expanded into its candidate pairs (SAT on the six face axes) only when its
  // bound beats every pending pair; the pair with the best bound is resolved (TubePairAxis and its
  // contact point); the search stops once `max_contacts` contacts at least as deep as every
  // remaining bound are known, so the kept set is exactly the deepest one and a rim-face contact
  // spanning thirty planks costs a few pair resolutions.
  auto plank_less = [](const PlankEntry& a, const PlankEntry& b) {
    if (a.depth_bound_m != b.depth_bound_m) return a.depth_bound_m < b.depth_bound_m;
    return a.inner_plank > b.inner_plank;
  };
  auto pair_less = [](const Candidate& a, const Candidate& b) {
    if (a.depth_bound_m != b.depth_bound_m) return a.depth_bound_m < b.depth_bound_m;
    if (a.outer_plank != b.outer_plank) return a.outer_plank > b.outer_plank;
    return a.inner_plank > b.inner_plank;
  };
  // Fewer candidates than the cap (every pair requested, as contact_features.hpp does): the branch
  // and bound would resolve every candidate, so planks and pairs are taken from the vectors' backs
  // without its heaps; the contacts are sorted below, so the result is the same.
  const bool every = window_pairs < static_cast<double>(cap);
  if (!every) std::make_heap(planks.begin(), planks.end(), plank_less);
  std::vector<ContactPoint>& out = result->contacts;
  thread_local std::vector<double> depths;  // min-heap of the `cap` deepest depths found so far
  depths.clear();
  const double no_bound = -std::numeric_limits<double>::infinity();
  while (!planks.empty() || !pairs.empty()) {
    bool take_plank = pairs.empty();
    if (!every) {
      const double plank_top = planks.empty() ? no_bound : planks.front().depth_bound_m;
      const double pair_top = pairs.empty() ? no_bound : pairs.front().depth_bound_m;
      const double kth = depths.size() >= cap ? depths.front() : no_bound;
      if (std::max(plank_top, pair_top) <= kth) break;
      take_plank = plank_top > pair_top;
    }
    if (take_plank) {
      if (!every) std::pop_heap(planks.begin(), planks.end(), plank_less);
      const PlankEntry e = planks.back();
      planks.pop_back();
      const Eigen::Matrix3d& Rk = inner_rotations[static_cast<size_t>(e.inner_plank)];
      const Eigen::Vector3d& ck = inner_centres[static_cast<size_t>(e.inner_plank)];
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
        int face_axis = -1;
        const double bound = FaceAxesOverlap(shapes_->outer_rotations[static_cast<size_t>(j)], h_out, Rk, h_in,
                                             ck - shapes_->outer_centres[static_cast<size_t>(j)], &face_axis);
        if (bound < -margin) continue;
        // Tilted planks: a face axis that separates the pair by more than rounding (FaceAxesOverlap
        // and TubePairAxis evaluate the same axis in different orders) makes TubePairAxis report it
        // separated, so resolving it is wasted work; with every pair requested (contact_features.hpp)
        // these were a sixth of the resolved pairs. The parallel (3-DOF) path is left as it was.
        if (!parallel && bound < -kProvenSeparation_m) continue;
        pairs.push_back(Candidate{bound, j, e.inner_plank, face_axis});
        if (!every) std::push_heap(pairs.begin(), pairs.end(), pair_less);
      }
      continue;
    }
    if (!every) std::pop_heap(pairs.begin(), pairs.end(), pair_less);
    const Candidate cand = pairs.back();
    pairs.pop_back();
    ++result->narrow_phase_pairs;
    const Eigen::Matrix3d& Rj = shapes_->outer_rotations[static_cast<size_t>(cand.outer_plank)];
    const Eigen::Vector3d& cj = shapes_->outer_centres[static_cast<size_t>(cand.outer_plank)];
    const Eigen::Matrix3d& Rk = inner_rotations[static_cast<size_t>(cand.inner_plank)];
    const Eigen::Vector3d& ck = inner_centres[static_cast<size_t>(cand.inner_plank)];
    // Depth and normal: the tube-surface SAT (TubePairAxis); a = outer plank, b = inner plank, so
    // the normal points out of the outer pipe towards the inner pipe.
    const Eigen::Vector3d d = ck - cj;
    const PairAxis axis = parallel ? ParallelPairAxis(Rj, Rk, d, cand.depth_bound_m, cand.face_axis)
                                   : TubePairAxis(Rj, h_out, Rk, h_in, d);
    if (axis.separated) continue;
    ContactPoint cp;
    cp.outer_plank = cand.outer_plank;
    cp.inner_plank = cand.inner_plank;
    Eigen::Vector3d point_O;
    if (axis.face_of == 2) {
      point_O = EdgeContactPoint(cj, Rj, h_out, ck, Rk, h_in, axis);
    } else if (!FaceContactPoint(cj, Rj, h_out, ck, Rk, h_in, axis, &point_O)) {
      continue;
    }
    cp.position_world_m = T_world_outer * point_O;
    cp.normal_world = T_world_outer.linear() * axis.normal;
    cp.depth_m = axis.depth_m;
    out.push_back(cp);
    if (every) continue;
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
