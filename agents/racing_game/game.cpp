#include "agents/racing_game/game.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/rules.h"

namespace pitwall::racing {

double section_distance(const Track& track, int k, int a, int b) {
  const Checkpoint& cp = track.checkpoint(k);
  if (cp.type == SectionType::Straight) {
    const double w = track.lane_distance(a, b);
    return std::sqrt(w * w + cp.length * cp.length);
  }
  const double rk = cp.lane_radius.at(static_cast<size_t>(a));
  const double rk1 = cp.lane_radius.at(static_cast<size_t>(b));
  return 0.5 * (rk + rk1) * std::abs(cp.angle);
}

double v_star(bool straight, double lane_radius, double wear, double a_max, double a_min, double v_max) {
  if (straight) return v_max;
  const double a_lat = a_max - (a_max - a_min) * wear;
  return std::min(std::sqrt(std::max(a_lat, 0.0) * lane_radius), v_max);
}

TimeUpdate time_update(double d, double v0, double v1, double vs, double a, double b) {
  TimeUpdate r;
  if (v1 > vs) {
    r.kind = TimeCase::AboveVStar;
    return r;
  }
  // The speed change itself must fit in d.
  if ((v1 > v0 && (v1 * v1 - v0 * v0) / (2.0 * a) > d) || (v1 < v0 && (v0 * v0 - v1 * v1) / (2.0 * b) > d)) {
    r.kind = TimeCase::CannotReach;
    return r;
  }
  if (vs >= v0) {
    const double cruise = (d - (vs * vs - v0 * v0) / (2.0 * a) - (vs * vs - v1 * v1) / (2.0 * b)) / vs;
    if (cruise >= 0.0) {
      r.kind = TimeCase::Cruise;
      r.dt = (vs - v0) / a + (vs - v1) / b + cruise;
    } else {
      // Highest speed reachable that still brakes to v1 at the end:
      // sqrt((-2dba - b v0^2 - a v1^2) / (-a - b)).
      const double peak = std::sqrt((-2.0 * d * b * a - b * v0 * v0 - a * v1 * v1) / (-a - b));
      r.kind = TimeCase::Peak;
      r.dt = (peak - v0) / a + (peak - v1) / b;
    }
    return r;
  }
  const double cruise = (d - (v0 * v0 - vs * vs) / (2.0 * b) - (vs * vs - v1 * v1) / (2.0 * b)) / vs;
  if (cruise >= 0.0) {
    r.kind = TimeCase::BrakeCruise;
    r.dt = (v0 - vs) / b + (vs - v1) / b + cruise;
  } else {
    r.kind = TimeCase::NoRoom;
  }
  return r;
}

double wear_update(bool straight, double d, double v1, double r_k, double r_k1, double l_straight, double l_curve) {
  if (straight) return d * l_straight;
  return 2.0 * d * l_curve * v1 * v1 / (r_k + r_k1);
}

double team_score(int i, const double* times, const int* teams, int n, double zeta) {
  double own = times[i];
  double mates = 0.0, others = 0.0;
  int team_size = 1, num_others = 0;
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    if (teams[j] == teams[i]) {
      mates += times[j];
      ++team_size;
    } else {
      others += times[j];
      ++num_others;
    }
  }
  const double against = num_others > 0 ? (1.0 + zeta * (team_size - 1)) * others / num_others : 0.0;
  return own + zeta * mates - against;
}

// ---- RacingGame ----

RacingGame::RacingGame(std::shared_ptr<const Model> model, const std::vector<PlayerState>& players)
    : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("RacingGame: no model");
  if (players.empty() || players.size() > static_cast<size_t>(kMaxPlayers))
    throw std::invalid_argument("RacingGame: 1 to 8 players");
  if (static_cast<int>(players.size()) != model_->num_players)
    throw std::invalid_argument("RacingGame: player count differs from the model's");
  n_ = static_cast<int8_t>(players.size());
  for (size_t i = 0; i < players.size(); ++i) {
    if (players[i].step < model_->first_step) throw std::invalid_argument("RacingGame: player before the first step");
    players_[i] = players[i];
  }
  update_turn();
}

void RacingGame::update_turn() {
  int best = -1;
  for (int i = 0; i < n_; ++i) {
    const PlayerState& p = players_[static_cast<size_t>(i)];
    if (p.step >= model_->final_step) continue;
    if (best < 0) {
      best = i;
      continue;
    }
    const PlayerState& q = players_[static_cast<size_t>(best)];
    if (p.step < q.step ||
        (p.step == q.step && (p.time_cs < q.time_cs || (p.time_cs == q.time_cs && p.speed_cms > q.speed_cms))))
      best = i;
  }
  to_move_ = static_cast<int8_t>(best);
}

bool RacingGame::lane_allowed(const PlayerState& p, const Section& s, int lane, int8_t* l_out) const {
  const int l = next_lane_changes(p.lane_changes, s.straight, s.next_straight, p.lane, lane);
  *l_out = static_cast<int8_t>(std::min(l, 100));
  const int step = model_->params.max_lane_step;
  if (step > 0 && std::abs(lane - p.lane) > step) return false;
  return !illegal_lane_change(p.lane_changes, l, s.next_straight, model_->lane_limit);
}

Outcome RacingGame::evaluate(int player, int32_t action) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(player)];
  const Section& s = m.section(p.step);
  const int lane = action / m.bands;
  const int band = action % m.bands;
  Outcome o;
  int8_t l_next = 0;
  if (!lane_allowed(p, s, lane, &l_next)) {
    o.verdict = Verdict::LaneChangeLimit;
    return o;
  }
  const double vs = v_star(s.straight, s.radius[p.lane], p.wear / 10000.0, m.a_max, m.a_min, m.v_max);
  return evaluate_lane(player, lane, band, vs, l_next);
}

Outcome RacingGame::evaluate_lane(int player, int lane, int band, double vs, int8_t l_next) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(player)];
  const Section& s = m.section(p.step);
  Outcome o;
  const double v0 = p.speed_cms / 100.0;
  const double v1 = m.band_v[band];
  const double d = s.distance[p.lane][lane];
  const TimeUpdate tu = time_update(d, v0, v1, vs, m.accel, m.brake);
  o.time_case = tu.kind;
  if (!tu.legal()) {
    o.verdict = tu.kind == TimeCase::AboveVStar    ? Verdict::AboveVStar
                : tu.kind == TimeCase::CannotReach ? Verdict::CannotReach
                                                   : Verdict::NoRoom;
    return o;
  }
  o.dt = tu.dt;
  const int32_t t_next = p.time_cs + static_cast<int32_t>(std::lround(tu.dt * 100.0));
  const int step_next = p.step + 1;
  for (int j = 0; j < n_; ++j) {
    if (j == player) continue;
    const PlayerState& q = players_[static_cast<size_t>(j)];
    if (q.step == step_next && q.lane == lane && std::abs(q.time_cs - t_next) < m.collision_window_cs) {
      o.verdict = Verdict::Collision;
      return o;
    }
  }
  o.wear_delta = s.wear_fixed[p.lane][lane] + s.wear_per_v2[p.lane][lane] * v1 * v1;
  o.next.time_cs = t_next;
  o.next.step = static_cast<int16_t>(step_next);
  o.next.speed_cms = m.band_cms[band];
  o.next.wear = static_cast<int16_t>(std::min<long>(10000, p.wear + std::lround(o.wear_delta * 10000.0)));
  o.next.lane = static_cast<int8_t>(lane);
  o.next.lane_changes = l_next;
  return o;
}

Outcome RacingGame::fallback(int player, int32_t action) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(player)];
  const Section& s = m.section(p.step);
  int lane = action / m.bands;
  int8_t l_next = 0;
  if (!lane_allowed(p, s, lane, &l_next)) {
    lane = p.lane;
    lane_allowed(p, s, lane, &l_next);
  }
  const double vs = v_star(s.straight, s.radius[p.lane], p.wear / 10000.0, m.a_max, m.a_min, m.v_max);
  const double v = std::max(std::min(m.band_cms[0] / 100.0, vs), 1.0);
  const double d = s.distance[p.lane][lane];
  Outcome o;
  o.verdict = Verdict::Legal;
  o.dt = d / v;
  o.wear_delta = s.wear_fixed[p.lane][lane] + s.wear_per_v2[p.lane][lane] * v * v;
  o.next.time_cs = p.time_cs + static_cast<int32_t>(std::lround(o.dt * 100.0));
  o.next.step = static_cast<int16_t>(p.step + 1);
  o.next.speed_cms = static_cast<int16_t>(std::lround(v * 100.0));
  o.next.wear = static_cast<int16_t>(std::min<long>(10000, p.wear + std::lround(o.wear_delta * 10000.0)));
  o.next.lane = static_cast<int8_t>(lane);
  o.next.lane_changes = l_next;
  return o;
}

int RacingGame::legal_actions(int32_t* out) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(current_player())];
  const Section& s = m.section(p.step);
  const double vs = v_star(s.straight, s.radius[p.lane], p.wear / 10000.0, m.a_max, m.a_min, m.v_max);
  int n = 0;
  for (int lane = 0; lane < m.lanes; ++lane) {
    int8_t l = 0;
    if (!lane_allowed(p, s, lane, &l)) continue;
    for (int band = 0; band < m.bands; ++band)
      if (evaluate_lane(to_move_, lane, band, vs, l).legal()) out[n++] = lane * m.bands + band;
  }
  if (n > 0) return n;
  for (int lane = 0; lane < m.lanes; ++lane) {
    int8_t l = 0;
    if (lane_allowed(p, s, lane, &l)) out[n++] = lane * m.bands;
  }
  return n;
}

void RacingGame::apply(int32_t action) {
  Outcome o = action == cached_action_ ? cached_ : evaluate(to_move_, action);
  cached_action_ = -1;
  if (!o.legal()) o = fallback(to_move_, action);
  players_[static_cast<size_t>(current_player())] = o.next;
  update_turn();
}

double RacingGame::score(int player) const {
  double times[kMaxPlayers];
  for (int j = 0; j < n_; ++j) times[j] = players_[static_cast<size_t>(j)].time_cs / 100.0;
  return team_score(player, times, model_->team, n_, model_->params.zeta);
}

void RacingGame::returns(double* out) const {
  const Model& m = *model_;
  double times[kMaxPlayers];
  for (int j = 0; j < n_; ++j) times[j] = players_[static_cast<size_t>(j)].time_cs / 100.0;
  for (int i = 0; i < n_; ++i) {
    int team_size = 0;
    for (int j = 0; j < n_; ++j) team_size += m.team[j] == m.team[i];
    const double weight = 1.0 + m.params.zeta * (team_size - 1);
    out[i] = -team_score(i, times, m.team, n_, m.params.zeta) / (weight * m.params.time_scale_s);
  }
}

}  // namespace pitwall::racing
