// The racing game's cost as a list of named terms (ilqgames style): each term
// adds its part of every player's quadratic cost to the game's matrices, and
// RacingGame builds the game from a list of them (racing_costs() by default).
// The equations are in racing_lq.h; a term's name is the word used there.
//
// Costs are in deviation coordinates dx = x - rho_t around the reference, so
// a term f(x) adds its Hessian to Q and its gradient at the reference to l
// (the paper's sums carry no factor 1/2, so a weight w enters Q as 2 w).
// Terms only add: the game's total cost is the sum of the list in list order.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "agents/lq/nash.h"

namespace pitwall::lq_game {

struct Kart;
struct Options;

// Index of each state in a player's block of the joint state (x, y, v, heading).
inline constexpr int kX = 0, kY = 1, kV = 2, kH = 3;

// Reference states rho_t (rows x, y, v, heading; columns t = 0..T) of one player.
using Reference = Eigen::Matrix<double, 4, Eigen::Dynamic>;

// What a term sees: the players of the game (participants, ego first), each
// one's kart and reference, and the options (weights, horizon).
struct CostContext {
  const Options& options;
  const std::vector<Kart>& karts;
  const std::vector<int>& participants;     // player -> index into karts
  const std::vector<Reference>& reference;  // per player (at least players() entries)

  int players() const { return static_cast<int>(participants.size()); }
  const Kart& kart(int player) const;
};

// One named term: adds player i's share of the cost, at every stage, to g.
struct CostTerm {
  const char* name;
  void (*add)(const CostContext& c, int i, lq::Game& g);
};

// The terms of racing_lq.h, one function each.
// inputs: r_accel (a_i - a_ref,i)^2 + r_yaw (w_i - w_ref,i)^2, stages 0..T-1.
void add_input_effort(const CostContext& c, int i, lq::Game& g);
// own, lqng_obj1: rho1 |p_i - g_i|^2.
void add_own_waypoint(const CostContext& c, int i, lq::Game& g);
// own, lqng_obj1: rho2 (v_i - V_i)^2.
void add_own_speed(const CostContext& c, int i, lq::Game& g);
// own, lqng_obj1: rho3 (h_i - Theta_i,t)^2 (the target is the reference heading).
void add_own_heading(const CostContext& c, int i, lq::Game& g);
// mate / rival, lqng_obj2: +rho4 |p_j - g_j|^2 for teammates, -rho5 for opponents.
void add_others_waypoints(const CostContext& c, int i, lq::Game& g);
// apart, lqng_obj3: -w_ij |p_j - p_i|^2, w_ij = rho6 min(1, (separation_scale / d0)^2).
void add_separation(const CostContext& c, int i, lq::Game& g);

// The paper's game: inputs, own waypoint, own speed, own heading, others'
// waypoints, separation.
const std::vector<CostTerm>& racing_costs();

}  // namespace pitwall::lq_game
