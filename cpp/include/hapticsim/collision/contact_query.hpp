// Contact detection between the inner and the outer pipe (paper Sec. 3.4.1): δ_coll and the contact
// set PT = {(pt_i, n_i)} with penetration depths, on a box-plank decomposition of both tubes.
//
// Representation (see DEVELOPERS.md, "Contacts"): both tubes are decomposed into
// PipeSceneParams::collision_segments box planks (PipeScene::outer_planks / inner_planks). A candidate
// pair's depth and normal come from a separating-axis test over the axes that belong to the tube
// surfaces: the planks' axial and radial face normals and the cross products of a rim edge
// (tangential) with the other plank's tangential or axial edges. A plank's side faces are internal
// to its tube (glued to its neighbours), so they and the other edge pairs only prove separation. The
// contact point is computed for that axis (edge-edge closest points, or the incident face clipped to
// the reference face). FCL's box-box routine (fcl::collide on two fcl::Boxd), which the paper's FCL
// narrow phase offers and this query used before, does not return the least penetration axis: it
// takes an edge-edge axis only when the best face axis penetrates more than 1.05 times as deep (so
// its depth can exceed the pair's least penetration by up to 5 %), and it counts the side faces,
// which gave a tilted inner pipe sideways normals. For parallel pipes the results equal FCL's to
// rounding wherever FCL's axis was not a side face. FCL still tests the pad (cylinder against box);
// its GJK/EPA on meshes or on cylinder-box pairs is no depth authority either (MEASURED.md).
// A two-stage broad phase written for tubes prunes the pairs: (1) whole pipes — no axial overlap,
// or the inner pipe's material provably inside the bore clear of the wall, or provably outside the
// outer surface, means no contact without any narrow-phase test; (2) per plank — an inner plank whose
// cross-section extent cannot reach the wall's radial band is skipped, and the survivors are tested
// only against the outer planks inside their angular window. A translating inner pipe pressed on the
// wall tests a handful of pairs; a coaxial one tests none.
//
// Conventions: contact normals are unit vectors in the world frame pointing OUT of the outer pipe's
// surface towards the inner pipe (the direction the inner pipe must move to separate); depths are
// positive penetration distances in metres along that normal. The pairwise depth is the pair's least
// penetration over the tube-surface axes: the local penetration of the two tube walls, which the
// analytic oracle in tests/cpp/collision checks for coaxial and tilted pipes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <vector>

#include "hapticsim/geometry/pipe.hpp"

namespace hapticsim {

struct ContactRequest {
  int max_contacts = 4;                // contact cap: the deepest `max_contacts` plank-pair contacts are kept
  bool check_pad = true;               // also report whether the inner pipe touches the success pad
  double broad_phase_margin_m = 1e-4;  // conservative slack in the culling tests

  void Validate() const;
};

// One contact per touching plank pair: the pair's depth and normal (above), at the centroid of the
// clipped incident-face points tied with the deepest one (a face-on-face patch at its middle) or
// midway between the closest points of two edges.
struct ContactPoint {
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();  // midway between the two surfaces
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitX();     // out of the outer pipe, towards inner
  double depth_m = 0.0;                                        // penetration along normal_world
  int outer_plank = -1;                                        // indices into PipeScene planks
  int inner_plank = -1;
};

struct ContactResult {
  bool in_collision = false;           // δ_coll
  std::vector<ContactPoint> contacts;  // PT, deepest first (ties broken by plank indices)
  double max_depth_m = 0.0;            // depth of contacts[0], 0 when none
  // pt_closest of Eq. 4-8: the centroid of the contacts tied (within 1 µm) with the deepest one
  // (several plank pairs share the deepest depth on a rim face), and the deepest contact's normal.
  Eigen::Vector3d closest_point_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d closest_normal_world = Eigen::Vector3d::UnitX();
  bool pad_contact = false;    // the inner pipe touches the success pad
  int narrow_phase_pairs = 0;  // plank pairs tested by the narrow phase (diagnostics)

  void Clear();
};

// Immutable query object: holds the planks and the pad's FCL geometry built from a PipeScene. Query() is const and safe
// to call concurrently from several threads with distinct results.
class ContactQuery {
 public:
  explicit ContactQuery(const PipeScene& scene);
  ~ContactQuery();
  ContactQuery(const ContactQuery&) = delete;
  ContactQuery& operator=(const ContactQuery&) = delete;

  const PipeScene& scene() const { return scene_; }

  // Throws std::invalid_argument if a pose is not a finite rigid transform or the request is invalid.
  void Query(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
             const ContactRequest& request, ContactResult* result) const;
  ContactResult Query(const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
                      const ContactRequest& request = ContactRequest()) const;

 private:
  struct FclShapes;
  PipeScene scene_;
  std::unique_ptr<FclShapes> shapes_;
};

}  // namespace hapticsim
