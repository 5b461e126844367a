// The low-level LQ racing game: reference construction, linearisation and
// cost matrices for the Nash solver (equations in racing_lq.h).
#include "agents/lq_game/racing_lq.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace pitwall::lq_game {

Controls to_command(double accel, double yaw_rate, double speed, const Options& o) {
  Controls c;
  double thr = accel >= 0.0 ? accel / o.max_accel : accel / o.max_brake;
  if (accel != 0.0 && std::abs(thr) < 0.01) thr = std::copysign(0.01, thr);
  c.throttle = std::clamp(thr, -1.0, 1.0);
  c.steer = std::clamp(yaw_rate * o.min_turn_radius / std::max(speed, 1.0), -1.0, 1.0);
  return c;
}

void reference_inputs(const Kart& k, const Options& o, double& accel, double& yaw_rate) {
  const double dx = k.target_x - k.x, dy = k.target_y - k.y;
  const double dist = std::max(std::hypot(dx, dy), 0.5);
  const double alpha = std::atan2(dy, dx) - k.heading;
  const double w_max = std::abs(k.v) / o.min_turn_radius;
  yaw_rate = std::clamp(k.v * 2.0 * std::sin(alpha) / dist, -w_max, w_max);
  accel = std::clamp(o.speed_gain * (k.target_speed - k.v), -o.max_brake, o.max_accel);
}

RacingGame::RacingGame(Options options, std::vector<CostTerm> terms) : options_(options), terms_(std::move(terms)) {
  if (options_.steps < 1) throw std::invalid_argument("lq_game: steps must be at least 1");
  if (options_.max_players < 1) throw std::invalid_argument("lq_game: max_players must be at least 1");
  if (!(options_.dt > 0.0)) throw std::invalid_argument("lq_game: dt must be positive");
  for (int p = 1; p <= options_.max_players; ++p) {
    lq::Dimensions d{4 * p, std::vector<int>(static_cast<size_t>(p), 2), options_.steps};
    games_.push_back(std::make_unique<lq::Game>(d));
    lq::SolverOptions so;
    so.values_at_start = false;  // only the first input is used: gains-only mode
    solvers_.push_back(std::make_unique<lq::Solver>(d, so));
  }
  participants_.reserve(static_cast<size_t>(options_.max_players));
  ref_.assign(static_cast<size_t>(options_.max_players), Reference::Zero(4, options_.steps + 1));
  a_ref_.assign(static_cast<size_t>(options_.max_players), 0.0);
  w_ref_.assign(static_cast<size_t>(options_.max_players), 0.0);
}

Result RacingGame::solve(const std::vector<Kart>& karts, int ego) {
  if (ego < 0 || ego >= static_cast<int>(karts.size())) throw std::out_of_range("lq_game: ego index");
  // Participants: ego, then the nearest active karts within the radius.
  participants_.clear();
  participants_.push_back(ego);
  candidates_.clear();
  const Kart& me = karts[static_cast<size_t>(ego)];
  for (int j = 0; j < static_cast<int>(karts.size()); ++j) {
    if (j == ego || !karts[static_cast<size_t>(j)].active) continue;
    const double d = std::hypot(karts[static_cast<size_t>(j)].x - me.x, karts[static_cast<size_t>(j)].y - me.y);
    if (d <= options_.radius) candidates_.emplace_back(d, j);
  }
  std::sort(candidates_.begin(), candidates_.end());
  for (const auto& [d, j] : candidates_) {
    if (static_cast<int>(participants_.size()) >= options_.max_players) break;
    participants_.push_back(j);
  }
  const int p = static_cast<int>(participants_.size());
  last_players_ = p;
  lq::Game& g = *games_[static_cast<size_t>(p - 1)];
  lq::Solver& s = *solvers_[static_cast<size_t>(p - 1)];
  build(karts, g);
  const lq::SolveResult sr = s.solve(g);
  total_regularised_ += sr.regularised;

  Result r;
  r.players = p;
  r.regularised = sr.regularised;
  r.ok = sr.ok;
  r.accel_ref = a_ref_[0];
  r.yaw_ref = w_ref_[0];
  // dx_0 = 0: du_0 = -alpha_0.
  double a = a_ref_[0] - s.alpha(0)(0);
  double w = w_ref_[0] - s.alpha(0)(1);
  if (!sr.ok || !std::isfinite(a) || !std::isfinite(w)) {
    a = a_ref_[0];
    w = w_ref_[0];
  }
  const double w_max = std::max(std::abs(me.v), 1.0) / options_.min_turn_radius;
  r.accel = std::clamp(a, -options_.max_brake, options_.max_accel);
  r.yaw_rate = std::clamp(w, -w_max, w_max);
  return r;
}

void RacingGame::build(const std::vector<Kart>& karts, lq::Game& g) {
  g.set_zero();
  roll_out_references(karts);
  linearise_dynamics(g);
  const CostContext context{options_, karts, participants_, ref_};
  for (int i = 0; i < context.players(); ++i)
    for (const CostTerm& term : terms_) term.add(context, i, g);
}

void RacingGame::roll_out_references(const std::vector<Kart>& karts) {
  const double dt = options_.dt;
  for (size_t k = 0; k < participants_.size(); ++k) {
    const Kart& kt = karts[static_cast<size_t>(participants_[k])];
    double a = 0, w = 0;
    reference_inputs(kt, options_, a, w);
    a_ref_[k] = a;
    w_ref_[k] = w;
    Reference& rho = ref_[k];
    rho(kX, 0) = kt.x;
    rho(kY, 0) = kt.y;
    rho(kV, 0) = kt.v;
    rho(kH, 0) = kt.heading;
    for (int t = 0; t < options_.steps; ++t) {
      rho(kX, t + 1) = rho(kX, t) + rho(kV, t) * std::cos(rho(kH, t)) * dt;
      rho(kY, t + 1) = rho(kY, t) + rho(kV, t) * std::sin(rho(kH, t)) * dt;
      rho(kV, t + 1) = rho(kV, t) + a * dt;
      rho(kH, t + 1) = rho(kH, t) + w * dt;
    }
  }
}

void RacingGame::linearise_dynamics(lq::Game& g) const {
  const double dt = options_.dt;
  for (int t = 0; t < options_.steps; ++t) {
    auto& A = g.A(t);
    A.setIdentity();
    auto& B = g.B(t);
    for (size_t k = 0; k < participants_.size(); ++k) {
      const Reference& rho = ref_[k];
      const int b = 4 * static_cast<int>(k), u = 2 * static_cast<int>(k);
      const double v = rho(kV, t), h = rho(kH, t);
      A(b + kX, b + kV) = std::cos(h) * dt;
      A(b + kX, b + kH) = -v * std::sin(h) * dt;
      A(b + kY, b + kV) = std::sin(h) * dt;
      A(b + kY, b + kH) = v * std::cos(h) * dt;
      B(b + kV, u) = dt;
      B(b + kH, u + 1) = dt;
    }
  }
}

}  // namespace pitwall::lq_game
