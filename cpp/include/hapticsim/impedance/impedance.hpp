// Impedance rendering of the contact resistance on the haptic handle (paper Sec. 3.3, Eq. 1 and
// Eq. 2, with Eq. 10 of Sec. 3.4.2 reconciled into Eq. 2's rule), plus the x_0 anchor latch.
//
// Sign convention (shared with the rest of the engine): the contact normal n is a unit vector
// pointing OUT of the outer pipe's surface towards the inner pipe (the direction the inner pipe
// must move to separate). Positions x are the handle / inner-pipe position in metres, world frame.
//
// Per frame t the environment calls RenderImpedance with x^t and δ_coll(x^t) from the contact query:
//   * collision onset (δ_coll becomes 1): the anchor x_0 is latched to x^t;
//   * in contact: x_dis = x^t − x_0, ẋ_dis and ẍ_dis are backward differences over dt_s, δ_mov from
//     Eq. 2 and the force from Eq. 1;
//   * separation (δ_coll = 0): the anchor is released and only g_c is rendered.
// The previous position always advances to x^t, whatever the branch.
#pragma once

#include <Eigen/Core>

namespace hapticsim {

// Motions shorter than this, and anchor offsets shorter than this, count as zero (m).
inline constexpr double kZeroDisplacementThresholdM = 1e-12;

// Isotropic impedance of Eq. 1. Defaults are typical of a stiff virtual wall rendered on a
// Franka Emika Panda class arm: K_c = 20 kN/m, B_c = 50 N·s/m, M_c = 0 kg. Inertia shaping is off by
// default because ẍ_dis is a second backward difference of measured positions (noise grows as
// 1/dt²); set inertia_kg > 0 to enable it.
// How the desired position x_0 of Eq. 1 behaves while a contact lasts.
//  kLatched: the paper's rule, x_0 latched at collision onset and held until separation. Since the
//    anchor also resists sliding along the wall (Sec. 3.3 says so itself), a long slide builds up
//    K_c times the slide distance.
//  kProxy: a proxy / god-object: every frame x_0 is put back on the surface (its normal offset from
//    x is the penetration depth from the contact query, so K_c·x_dis along n is the penalty force of
//    the true penetration whatever the contact's history), and its tangential offset is bounded by
//    a Coulomb friction cone: when K_c·|x_dis_t| would exceed μ·K_c·depth the anchor slips along the
//    surface. Sticking below the cone, sliding with friction μ·|F_n| above it.
enum class AnchorMode : int { kLatched = 0, kProxy = 1 };

struct ImpedanceParams {
  double stiffness_n_per_m = 20000.0;                                // K_c (the paper's "very large K_c"), > 0
  double damping_n_s_per_m = 50.0;                                   // B_c, >= 0
  double inertia_kg = 0.0;                                           // M_c, >= 0
  Eigen::Vector3d gravity_compensation_n = Eigen::Vector3d::Zero();  // g_c, constant, finite
  AnchorMode anchor_mode = AnchorMode::kLatched;                     // the paper's Eq. 1 by default
  double friction_coefficient = 0.3;  // μ of the kProxy friction cone (dry steel on steel), >= 0
  // Eq. 2 treats m̂·ĉ >= −tolerance as "not moving away" (u(0) = 1 extended by a small band), so
  // motion within ~asin(tolerance) of tangential keeps the resistance despite the few tenths of a
  // degree of noise in the ray-cast normal. 0 is the paper's exact u(s >= 0); in [0, 1).
  double tangential_motion_tolerance = 0.0;

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

// Per-handle state carried between frames (one per environment; no globals).
struct ImpedanceState {
  bool in_contact = false;                                            // δ_coll of the previous frame
  Eigen::Vector3d anchor_m = Eigen::Vector3d::Zero();                 // x_0, meaningful only while in_contact
  bool has_previous = false;                                          // false until the first frame is rendered
  Eigen::Vector3d previous_position_m = Eigen::Vector3d::Zero();      // x^{t−1}
  Eigen::Vector3d previous_displacement_m = Eigen::Vector3d::Zero();  // x_dis^{t−1}
  Eigen::Vector3d previous_displacement_rate_m_per_s = Eigen::Vector3d::Zero();  // ẋ_dis^{t−1}

  // Back to the default-constructed state (start of an episode).
  void Reset() { *this = ImpedanceState(); }
};

struct ImpedanceOutput {
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();  // F of Eq. 1, rendered on the handle (N)
  int delta_mov = 0;                                  // Eq. 2; reported as 0 without contact (not evaluated, no anchor)
  int delta_coll = 0;                                 // the in_collision input as 0/1
  Eigen::Vector3d displacement_m = Eigen::Vector3d::Zero();               // x_dis = x^t − x_0 (0 without contact)
  Eigen::Vector3d displacement_rate_m_per_s = Eigen::Vector3d::Zero();    // ẋ_dis
  Eigen::Vector3d displacement_accel_m_per_s2 = Eigen::Vector3d::Zero();  // ẍ_dis
  Eigen::Vector3d anchor_m = Eigen::Vector3d::Zero();                     // x_0 (0 without contact)
};

// Eq. 2 (and Eq. 10): motion indicator δ_mov(x^{t−1}, x^t | x_0) = u(m̂ · ĉ), u(s) = 1 if s >= 0 else 0,
// (with u(s) = 1 for s >= −tangential_tolerance, see ImpedanceParams) with the motion m̂ = (x^t − x^{t−1}) / ‖·‖ and the
// direction "that could lead to further collision" ĉ = (x^{t−1} − x_0) / ‖·‖. So δ_mov = 1 while the handle moves
// towards/into the contact (or tangentially, s = 0) and 0 when it moves away from it. Eq. 10 (Ind = (x^{t+1} −
// x_0)·(x^t − x_0), δ_mov = 0 if Ind >= 0) states the rule with the opposite sign and tests the displacement rather
// than the motion: taken literally it would drop the resistance whenever the handle stays on the
// penetrating side of x_0, i.e. exactly while it pushes into the wall, contradicting the text
// around both equations. We implement one consistent rule, Eq. 2's, for both. Degenerate cases:
// no motion (‖x^t − x^{t−1}‖ < kZeroDisplacementThresholdM) gives s = 0, δ_mov = 1 (holding still
// against the wall keeps the resistance); on the first frame of contact (first_contact_frame, the
// frame x_0 is latched, where Eq. 2's premise "collision already occurred at t−1" fails) or when
// ‖x^{t−1} − x_0‖ < kZeroDisplacementThresholdM, ĉ = −n (into the surface). contact_normal must be unit.
int MotionIndicator(const Eigen::Vector3d& previous_position_m, const Eigen::Vector3d& position_m,
                    const Eigen::Vector3d& anchor_m, const Eigen::Vector3d& contact_normal, bool first_contact_frame,
                    double tangential_tolerance = 0.0);

// Eq. 1: rendered force F = −δ_mov · δ_coll · (M_c ẍ_dis + B_c ẋ_dis + K_c x_dis) + g_c (N). The printed
// "+" in front of the impedance term would push the handle further into the wall; a resistance
// must oppose x_dis, so the impedance term is negated here. delta_mov and delta_coll must be 0 or 1.
Eigen::Vector3d ImpedanceForce(const ImpedanceParams& params, int delta_mov, int delta_coll,
                               const Eigen::Vector3d& displacement_m, const Eigen::Vector3d& displacement_rate_m_per_s,
                               const Eigen::Vector3d& displacement_accel_m_per_s2);

// One frame of the control loop (see the file comment): latches/releases x_0, computes x_dis and its
// backward differences (ẋ_dis = (x_dis^t − x_dis^{t−1})/dt_s, ẍ_dis = (ẋ_dis^t − ẋ_dis^{t−1})/dt_s, with
// x_dis^{t−1} = ẋ_dis^{t−1} = 0 on the onset frame), δ_mov (Eq. 2) and F (Eq. 1), and advances `state`.
// contact_normal must be finite always and unit length when in_collision (it is unused otherwise).
// dt_s > 0. Inputs are validated before `state` is touched: on a throw the state is unchanged.
// penetration_depth_m (>= 0, from the contact query) is used by AnchorMode::kProxy only.
// predicted_next_position_m (optional): x^{t+1} predicted from the commanded force and the momentum
// without the contact force. When given, δ_mov is evaluated on the predicted motion x^t -> x^{t+1}
// against x^t - x_0, the form Eq. 10 is written in (with Eq. 2's sign): the resistance is released
// when the operator/command would move the handle away, not when the wall's own spring pushes it
// back (which, evaluated on the past motion x^{t-1} -> x^t, makes a pressed handle chatter between
// 0 and 2F every tick). A kinematic caller (positions prescribed, no dynamics) passes nothing.
ImpedanceOutput RenderImpedance(const ImpedanceParams& params, ImpedanceState& state, const Eigen::Vector3d& position_m,
                                bool in_collision, const Eigen::Vector3d& contact_normal, double dt_s,
                                double penetration_depth_m = 0.0,
                                const Eigen::Vector3d* predicted_next_position_m = nullptr);

// AnchorMode::kProxy (see above): returns the anchor moved so that x − x_0 has normal component
// −depth·n and a tangential component no longer than μ·depth (Coulomb cone on the anchor spring).
Eigen::Vector3d ProjectProxyAnchor(const Eigen::Vector3d& anchor_m, const Eigen::Vector3d& position_m,
                                   const Eigen::Vector3d& contact_normal, double penetration_depth_m,
                                   double friction_coefficient);

}  // namespace hapticsim
