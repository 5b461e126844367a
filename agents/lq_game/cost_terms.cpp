// The racing game's named cost terms (equations in racing_lq.h).
#include "agents/lq_game/cost_terms.h"

#include <algorithm>
#include <cmath>

#include "agents/lq_game/racing_lq.h"

namespace pitwall::lq_game {

const Kart& CostContext::kart(int player) const {
  return karts[static_cast<size_t>(participants[static_cast<size_t>(player)])];
}

namespace {

const Reference& ref_of(const CostContext& c, int player) { return c.reference[static_cast<size_t>(player)]; }

// w |p_j - g_j|^2 on player j's position in player i's cost at stage t.
void add_waypoint_distance(const CostContext& c, int i, int j, double w, lq::Game& g) {
  const Kart& kj = c.kart(j);
  const Reference& rj = ref_of(c, j);
  const int bj = 4 * j;
  for (int t = 1; t <= c.options.steps; ++t) {
    auto& Q = g.Q(i, t);
    auto& l = g.l(i, t);
    Q(bj + kX, bj + kX) += 2.0 * w;
    Q(bj + kY, bj + kY) += 2.0 * w;
    l(bj + kX) += 2.0 * w * (rj(kX, t) - kj.target_x);
    l(bj + kY) += 2.0 * w * (rj(kY, t) - kj.target_y);
  }
}

}  // namespace

void add_input_effort(const CostContext& c, int i, lq::Game& g) {
  const Weights& W = c.options.weights;
  for (int t = 0; t < c.options.steps; ++t) {
    auto R = g.R(i, i, t);
    R(0, 0) = 2.0 * W.r_accel;
    R(1, 1) = 2.0 * W.r_yaw;
  }
}

void add_own_waypoint(const CostContext& c, int i, lq::Game& g) {
  add_waypoint_distance(c, i, i, c.options.weights.rho1, g);
}

void add_own_speed(const CostContext& c, int i, lq::Game& g) {
  const double w = c.options.weights.rho2;
  const Kart& ki = c.kart(i);
  const Reference& ri = ref_of(c, i);
  const int bi = 4 * i;
  for (int t = 1; t <= c.options.steps; ++t) {
    g.Q(i, t)(bi + kV, bi + kV) += 2.0 * w;
    g.l(i, t)(bi + kV) += 2.0 * w * (ri(kV, t) - ki.target_speed);
  }
}

void add_own_heading(const CostContext& c, int i, lq::Game& g) {
  const int bi = 4 * i;
  for (int t = 1; t <= c.options.steps; ++t) g.Q(i, t)(bi + kH, bi + kH) += 2.0 * c.options.weights.rho3;
}

void add_others_waypoints(const CostContext& c, int i, lq::Game& g) {
  const Weights& W = c.options.weights;
  for (int j = 0; j < c.players(); ++j) {
    if (j == i) continue;
    add_waypoint_distance(c, i, j, c.kart(j).team == c.kart(i).team ? W.rho4 : -W.rho5, g);
  }
}

void add_separation(const CostContext& c, int i, lq::Game& g) {
  const Options& o = c.options;
  const Kart& ki = c.kart(i);
  const Reference& ri = ref_of(c, i);
  const int bi = 4 * i;
  for (int j = 0; j < c.players(); ++j) {
    if (j == i) continue;
    const Kart& kj = c.kart(j);
    const Reference& rj = ref_of(c, j);
    const int bj = 4 * j;
    const double d0 = std::max(std::hypot(kj.x - ki.x, kj.y - ki.y), 1e-3);
    const double ws = o.weights.rho6 * std::min(1.0, (o.separation_scale / d0) * (o.separation_scale / d0));
    // -ws |d + dp_j - dp_i|^2 with d = rho_j - rho_i, per coordinate.
    for (int t = 1; t <= o.steps; ++t) {
      auto& Q = g.Q(i, t);
      auto& l = g.l(i, t);
      for (int k = 0; k < 2; ++k) {
        const double d = rj(k, t) - ri(k, t);
        Q(bi + k, bi + k) -= 2.0 * ws;
        Q(bj + k, bj + k) -= 2.0 * ws;
        Q(bi + k, bj + k) += 2.0 * ws;
        Q(bj + k, bi + k) += 2.0 * ws;
        l(bj + k) -= 2.0 * ws * d;
        l(bi + k) += 2.0 * ws * d;
      }
    }
  }
}

const std::vector<CostTerm>& racing_costs() {
  static const std::vector<CostTerm> terms = {
      {"inputs", add_input_effort},     {"own waypoint", add_own_waypoint},          {"own speed", add_own_speed},
      {"own heading", add_own_heading}, {"others' waypoints", add_others_waypoints}, {"separation", add_separation},
  };
  return terms;
}

}  // namespace pitwall::lq_game
