#include "hapticsim/collision/contact_features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"
#include "hapticsim/common/math.hpp"

namespace hapticsim {
namespace {

constexpr double kTieTolerance_m = 1e-6;

// Plank indices are in [0, n), so |a - b| < n and no modulo is needed (this runs for every pair of
// touching plank pairs: an integer division there was a third of the grouping's time).
int CircularDistance(int a, int b, int n) {
  const int d = std::abs(a - b);
  return std::min(d, n - d);
}

int Find(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

}  // namespace

void ContactFeatureParams::Validate() const {
  if (max_features < 1 || max_features > 64) {
    throw std::invalid_argument("max_features: must be in [1, 64], got " + std::to_string(max_features));
  }
  if (plank_window < 0 || plank_window > 16) {
    throw std::invalid_argument("plank_window: must be in [0, 16], got " + std::to_string(plank_window));
  }
  if (!(merge_angle_rad > 0.0 && merge_angle_rad < kPi)) {
    throw std::invalid_argument("merge_angle_rad: must be in (0, pi), got " + Format(merge_angle_rad));
  }
  RequireNonNegative("broad_phase_margin_m", broad_phase_margin_m);
}

void ContactFeatureResult::Clear() {
  in_collision = false;
  pad_contact = false;
  features.clear();
  narrow_phase_pairs = 0;
}

void GroupContactFeatures(const ContactResult& contacts, int outer_plank_count, int inner_plank_count,
                          const ContactFeatureParams& params, ContactFeatureResult* result) {
  if (result == nullptr) throw std::invalid_argument("result: must not be null");
  result->Clear();
  result->pad_contact = contacts.pad_contact;
  result->narrow_phase_pairs = contacts.narrow_phase_pairs;
  const std::vector<ContactPoint>& pts = contacts.contacts;
  const int n = static_cast<int>(pts.size());
  if (n == 0) return;
  if (outer_plank_count < 1 || inner_plank_count < 1) {
    throw std::invalid_argument("outer_plank_count, inner_plank_count: must be >= 1, got " +
                                std::to_string(outer_plank_count) + ", " + std::to_string(inner_plank_count));
  }
  const int n_outer = outer_plank_count;
  const int n_inner = inner_plank_count;
  thread_local std::vector<int> parent;
  parent.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    parent[static_cast<size_t>(i)] = i;
    const ContactPoint& c = pts[static_cast<size_t>(i)];
    if (c.outer_plank < 0 || c.outer_plank >= n_outer || c.inner_plank < 0 || c.inner_plank >= n_inner) {
      throw std::invalid_argument("contacts.contacts[" + std::to_string(i) + "]: plank indices (" +
                                  std::to_string(c.outer_plank) + ", " + std::to_string(c.inner_plank) +
                                  ") outside the plank counts (" + std::to_string(n_outer) + ", " +
                                  std::to_string(n_inner) + ")");
    }
  }
  const double cos_merge = std::cos(params.merge_angle_rad);
  // Pairs bucketed by outer plank: a pair can only join those in the buckets of the outer planks
  // within plank_window of its own (a few of the n - 1 others). The groups do not depend on the
  // order of the unions (a root is always the smallest index of its group), so neither do the features.
  thread_local std::vector<int> bucket_head;  // outer plank -> its first pair, -1 if none
  thread_local std::vector<int> bucket_next;  // pair -> the next pair on its outer plank, -1 at the end
  bucket_head.assign(static_cast<size_t>(n_outer), -1);
  bucket_next.resize(static_cast<size_t>(n));
  for (int i = n - 1; i >= 0; --i) {
    const int o = pts[static_cast<size_t>(i)].outer_plank;
    bucket_next[static_cast<size_t>(i)] = bucket_head[static_cast<size_t>(o)];
    bucket_head[static_cast<size_t>(o)] = i;
  }
  const int window = params.plank_window;
  const bool every_plank = 2 * window + 1 >= n_outer;  // the window covers the circumference
  for (int i = 0; i < n; ++i) {
    const ContactPoint& a = pts[static_cast<size_t>(i)];
    const int o_lo = every_plank ? 0 : a.outer_plank - window;
    const int o_hi = every_plank ? n_outer - 1 : a.outer_plank + window;
    for (int oo = o_lo; oo <= o_hi; ++oo) {
      const int o = oo < 0 ? oo + n_outer : (oo >= n_outer ? oo - n_outer : oo);
      for (int j = bucket_head[static_cast<size_t>(o)]; j >= 0; j = bucket_next[static_cast<size_t>(j)]) {
        if (j <= i) continue;
        const ContactPoint& b = pts[static_cast<size_t>(j)];
        if (CircularDistance(a.outer_plank, b.outer_plank, n_outer) > window) continue;
        if (CircularDistance(a.inner_plank, b.inner_plank, n_inner) > window) continue;
        if (a.normal_world.dot(b.normal_world) < cos_merge) continue;
        const int ra = Find(parent, i);
        const int rb = Find(parent, j);
        if (ra != rb) parent[static_cast<size_t>(std::max(ra, rb))] = std::min(ra, rb);
      }
    }
  }
  // The contacts come deepest first, so a group's root (its smallest index) is its deepest pair.
  thread_local std::vector<int> slot;  // root -> feature index
  slot.assign(static_cast<size_t>(n), -1);
  thread_local std::vector<int> tied;
  tied.clear();
  std::vector<ContactFeature>& out = result->features;
  for (int i = 0; i < n; ++i) {
    const int r = Find(parent, i);
    const ContactPoint& c = pts[static_cast<size_t>(i)];
    if (slot[static_cast<size_t>(r)] < 0) {
      slot[static_cast<size_t>(r)] = static_cast<int>(out.size());
      ContactFeature f;
      f.normal_world = c.normal_world;
      f.depth_m = c.depth_m;
      f.outer_plank = c.outer_plank;
      f.inner_plank = c.inner_plank;
      f.position_world_m.setZero();
      out.push_back(f);
      tied.push_back(0);
    }
    const int k = slot[static_cast<size_t>(r)];
    ContactFeature& f = out[static_cast<size_t>(k)];
    ++f.pairs;
    if (c.depth_m >= f.depth_m - kTieTolerance_m) {
      f.position_world_m += c.position_world_m;
      ++tied[static_cast<size_t>(k)];
    }
  }
  for (size_t k = 0; k < out.size(); ++k) out[k].position_world_m /= tied[k];
  // Already deepest first (roots in the contacts' order); keep the cap.
  if (static_cast<int>(out.size()) > params.max_features) out.resize(static_cast<size_t>(params.max_features));
  result->in_collision = true;
}

void QueryContactFeatures(const ContactQuery& query, const Eigen::Isometry3d& T_world_outer,
                          const Eigen::Isometry3d& T_world_inner, const ContactFeatureParams& params,
                          ContactFeatureResult* result) {
  if (result == nullptr) throw std::invalid_argument("result: must not be null");
  params.Validate();
  ContactRequest request;
  request.max_contacts = 1024;  // every touching plank pair
  request.check_pad = params.check_pad;
  request.broad_phase_margin_m = params.broad_phase_margin_m;
  thread_local ContactResult contacts;
  query.Query(T_world_outer, T_world_inner, request, &contacts);
  GroupContactFeatures(contacts, query.scene().outer_planks().count(), query.scene().inner_planks().count(), params,
                       result);
}

}  // namespace hapticsim
