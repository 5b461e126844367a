// The paper's low-level linear-quadratic Nash game (Sec. "Linear-Quadratic
// Nash Game Controller", eqs. lqng_obj1-lqng_dyn), built as matrices for the
// N-player solver of agents/lq/nash.h.
//
// Players: the ego and every other running kart within `radius` (8 m) of
// it, at most max_players, nearest first; ego is player 0 and the
// participant list fixes the order of the joint state, the joint input AND
// every player's cost matrices (one list, so they cannot disagree).
// Per kart state (x, y, v, heading), inputs (acceleration a, yaw rate w);
// horizon `steps` (3) of dt (0.02 s).
//
// Waypoints. Each player j has a target waypoint psi^j = (g_x, g_y, V): a
// point ahead on the path it is assumed to follow and a target speed (the
// controller supplies them). The heading target of eq. lqng_obj1 and the
// point of linearisation come from a pure-pursuit reference towards psi^j:
//   alpha = bearing(g - p) - h,   w_ref = v * 2 sin(alpha) / |g - p|
//   (clamped to |w| <= |v| / min_turn_radius),   a_ref = clamp(k_v (V - v), -max_brake, max_accel),
// rolled out with the unicycle x+ = x + v cos h dt, y+ = y + v sin h dt,
// v+ = v + a dt, h+ = h + w dt: reference states rho_t (t = 0..T), rho_0 =
// the current state. Theta_t = heading of rho_t is the heading target at
// stage t (the direction of the pure-pursuit arc to the waypoint): a single
// waypoint 5 m ahead cannot be reached in 0.06 s, so its own heading alone
// would only say "point at it"; the arc's heading says how fast to turn.
//
// Dynamics: linearised along the reference (time-varying A_t at rho_t; the
// paper linearises once at the initial state and drops the affine term,
// which is wrong by v dt (h - h0) terms): in deviation coordinates
// dx = x - rho_t, du = u - u_ref,
//   dx_{t+1} = A_t dx_t + B du_t,
//   A_t = I + dt [0 0 cos h_t  -v_t sin h_t; 0 0 sin h_t  v_t cos h_t; 0 0 0 0; 0 0 0 0],
//   B = dt [0 0; 0 0; 1 0; 0 1].
//
// Costs of player i on team mu (stages t = 1..T; the paper's sums without
// a factor 1/2, so Q entries are 2 rho):
//   own    rho1 |p_i - g_i|^2 + rho2 (v_i - V_i)^2 + rho3 (h_i - Theta_i,t)^2       (lqng_obj1)
//   mate   + rho4 |p_j - g_j|^2      j in mu \ {i}   (help them to their waypoint)   (lqng_obj2)
//   rival  - rho5 |p_j - g_j|^2      j not in mu     (hinder them)                   (lqng_obj2)
//   apart  - w_ij |p_j - p_i|^2      all j != i                                      (lqng_obj3)
//   inputs + r_accel (a_i - a_ref,i)^2 + r_yaw (w_i - w_ref,i)^2   (the paper leaves the input cost
//            implicit; it is needed for a well-posed problem). No cost on the others' inputs
//            (R_ij = 0, j != i).
// The separation weight of a pair is w_ij = rho6 min(1, (separation_scale / d0)^2), d0 the
// current distance: rho6 itself below separation_scale, falling off beyond, so the push apart
// (gradient 2 w d) does not grow with the distance as the paper's constant weight would (its
// gradient is largest at the edge of the 8 m game radius). rival and apart are concave, so
// a player's own problem may be non-convex: the solver checks and regularises (counted).
//
// Output: the ego's u_0 = u_ref - alpha_0 (dx_0 = 0), clamped to the kart's
// limits; to_command maps it to kart controls.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "agents/lq/nash.h"
#include "agents/lq_game/cost_terms.h"
#include "common/controls.h"

namespace pitwall::lq_game {

struct Weights {
  double rho1 = 0.05;  // own waypoint distance
  double rho2 = 1.0;   // own speed error
  double rho3 = 20.0;  // own heading error (towards the pursuit arc)
  double rho4 = 0.02;  // teammates' waypoint distance (help)
  double rho5 = 0.02;  // opponents' waypoint distance (hinder)
  double rho6 = 2.0;   // separation from every other kart
  double r_accel = 0.01;
  double r_yaw = 0.01;
};

struct Options {
  double dt = 0.02;
  int steps = 3;                  // horizon 0.06 s
  double radius = 8.0;            // karts within this distance are in the game
  int max_players = 4;            // ego + the nearest others
  double separation_scale = 2.0;  // metres, see w_ij
  double speed_gain = 3.0;        // k_v of the reference acceleration, 1/s
  double max_accel = 7.0;
  double max_brake = 16.0;
  double min_turn_radius = 2.0;
  Weights weights;
};

// One kart as the game sees it.
struct Kart {
  double x = 0, y = 0, v = 0, heading = 0;
  int team = 0;
  double target_x = 0, target_y = 0;  // waypoint position g
  double target_speed = 0;            // waypoint speed V
  bool active = true;                 // false: finished / retired, not in the game
};

struct Result {
  double accel = 0.0;      // ego acceleration, m/s^2
  double yaw_rate = 0.0;   // ego yaw rate, rad/s
  double accel_ref = 0.0;  // the pure-pursuit reference the game started from
  double yaw_ref = 0.0;
  int players = 0;      // players in the game
  int regularised = 0;  // (player, stage) Hessians regularised in this solve
  bool ok = true;
};

// Kart controls from (a, w): throttle = a / max_accel (a > 0) or a / max_brake
// (a < 0), nudged to +-0.01 out of the physics' coasting dead band when a != 0;
// steer = w * min_turn_radius / max(v, 1), both clamped to [-1, 1].
Controls to_command(double accel, double yaw_rate, double speed, const Options& o);

// Pure-pursuit reference inputs of one kart (see above).
void reference_inputs(const Kart& k, const Options& o, double& accel, double& yaw_rate);

class RacingGame {
 public:
  // The game's cost is the sum of `terms` (cost_terms.h), added in list order.
  explicit RacingGame(Options options, std::vector<CostTerm> terms = racing_costs());

  const Options& options() const { return options_; }
  // Solves the game around karts[ego]. Allocates nothing after construction
  // (solvers and games for 1..max_players players are preallocated).
  Result solve(const std::vector<Kart>& karts, int ego);

  // Participants of the last solve (indices into karts, ego first).
  const std::vector<int>& participants() const { return participants_; }
  // The last game and its solution (for tests).
  const lq::Game& game() const { return *games_[static_cast<size_t>(last_players_ - 1)]; }
  const lq::Solver& solver() const { return *solvers_[static_cast<size_t>(last_players_ - 1)]; }
  long total_regularisations() const { return total_regularised_; }

 private:
  // The game of the current participants: references, dynamics, then the cost terms.
  void build(const std::vector<Kart>& karts, lq::Game& g);
  // Pure-pursuit references rho_t and their inputs, per participant.
  void roll_out_references(const std::vector<Kart>& karts);
  // A_t, B along the references (deviation coordinates).
  void linearise_dynamics(lq::Game& g) const;

  Options options_;
  std::vector<CostTerm> terms_;
  std::vector<std::unique_ptr<lq::Game>> games_;  // index p - 1: p players
  std::vector<std::unique_ptr<lq::Solver>> solvers_;
  std::vector<int> participants_;
  std::vector<std::pair<double, int>> candidates_;
  // Reference per participant: states rho_t (t = 0..T) and inputs.
  std::vector<Reference> ref_;
  std::vector<double> a_ref_, w_ref_;
  int last_players_ = 1;
  long total_regularised_ = 0;
};

}  // namespace pitwall::lq_game
