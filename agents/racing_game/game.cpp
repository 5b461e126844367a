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

RacingGame::Limits RacingGame::limits(const PlayerState& p, const Section& s, int c) const {
  const Model& m = *model_;
  const double wear = p.wear / 10000.0;
  // The paper reads the current lane's radius; the drivable model the tighter
  // of the two paths (a change towards the inside runs on a tighter arc).
  const bool drivable = m.params.entry_limit;
  const double r = s.straight ? 0.0 : drivable ? std::min(s.radius[p.choice], s.radius[c]) : s.radius[p.choice];
  Limits lim;
  lim.vs = v_star(s.straight, r, wear, m.a_max, m.a_min, m.v_max);
  lim.v1_max = lim.vs;
  if (drivable && !s.next_straight)
    lim.v1_max = std::min(lim.v1_max, v_star(false, s.next_radius[c], wear, m.a_max, m.a_min, m.v_max));
  return lim;
}

bool RacingGame::lane_allowed(const PlayerState& p, const Section& s, int c, int8_t* l_out) const {
  const int lane = s.end_lane[c];
  const int l = next_lane_changes(p.lane_changes, s.straight, s.next_straight, p.lane, lane);
  *l_out = static_cast<int8_t>(std::min(l, 100));
  const int step = model_->params.max_lane_step;
  if (step > 0 && std::abs(lane - p.lane) > step) return false;
  // The reserve is for the plan's own changes; the racing line's lanes are
  // the fixed-line twin's, legal by the referee's count.
  const bool on_line = c == model_->racing_line && p.choice == c;
  return !illegal_lane_change(p.lane_changes, l, s.next_straight,
                              on_line ? model_->line_lane_limit : model_->lane_limit);
}

Outcome RacingGame::evaluate(int player, int32_t action) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(player)];
  const Section& s = m.section(p.step);
  const int c = action / m.bands;
  const int band = action % m.bands;
  Outcome o;
  int8_t l_next = 0;
  if (!lane_allowed(p, s, c, &l_next)) {
    o.verdict = Verdict::LaneChangeLimit;
    return o;
  }
  return evaluate_lane(player, c, band, limits(p, s, c), l_next);
}

// The state after a move to choice c at speed v1 taking dt.
static PlayerState moved(const PlayerState& p, const Section& s, int c, double dt, int16_t speed_cms, double wear_delta,
                         int8_t l_next) {
  PlayerState n;
  n.time_cs = p.time_cs + static_cast<int32_t>(std::lround(dt * 100.0));
  n.step = static_cast<int16_t>(p.step + 1);
  n.speed_cms = speed_cms;
  n.wear = static_cast<int16_t>(std::min<long>(10000, p.wear + std::lround(wear_delta * 10000.0)));
  n.lane = s.end_lane[c];
  n.lane_changes = l_next;
  n.choice = static_cast<int8_t>(c);
  n.choice_changes = static_cast<int8_t>(std::min(100, p.choice_changes + (c != p.choice ? 1 : 0)));
  return n;
}

// The equations' section time dt with the ego's learned correction, never
// below a tenth of dt.
static double corrected(int player, const Section& s, double dt) {
  return player == 0 ? std::max(0.1 * dt, dt + s.ego_correction_s) : dt;
}

Outcome RacingGame::evaluate_lane(int player, int c, int band, const Limits& lim, int8_t l_next) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(player)];
  const Section& s = m.section(p.step);
  Outcome o;
  const double v0 = p.speed_cms / 100.0;
  const double v1 = m.band_v[band];
  const double d = s.distance[p.choice][c];
  TimeUpdate tu = time_update(d, v0, v1, lim.vs, m.accel, m.brake);
  if (tu.legal() && v1 > lim.v1_max) tu.kind = TimeCase::AboveVStar;
  o.time_case = tu.kind;
  if (!tu.legal()) {
    o.verdict = tu.kind == TimeCase::AboveVStar    ? Verdict::AboveVStar
                : tu.kind == TimeCase::CannotReach ? Verdict::CannotReach
                                                   : Verdict::NoRoom;
    return o;
  }
  o.dt = corrected(player, s, tu.dt);
  const int32_t t_next = p.time_cs + static_cast<int32_t>(std::lround(o.dt * 100.0));
  const int step_next = p.step + 1;
  const int lane = s.end_lane[c];
  for (int j = 0; j < n_; ++j) {
    if (j == player) continue;
    const PlayerState& q = players_[static_cast<size_t>(j)];
    if (q.step == step_next && q.lane == lane && std::abs(q.time_cs - t_next) < m.collision_window_cs) {
      o.verdict = Verdict::Collision;
      return o;
    }
  }
  o.wear_delta = s.wear_fixed[p.choice][c] + s.wear_per_v2[p.choice][c] * v1 * v1;
  o.next = moved(p, s, c, o.dt, m.band_cms[band], o.wear_delta, l_next);
  return o;
}

Outcome RacingGame::fallback(int player, int32_t action) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(player)];
  const Section& s = m.section(p.step);
  int c = action / m.bands;
  int8_t l_next = 0;
  if (!lane_allowed(p, s, c, &l_next)) {
    c = p.choice;
    lane_allowed(p, s, c, &l_next);
  }
  const Limits lim = limits(p, s, c);
  const double v = std::max(std::min(m.band_cms[0] / 100.0, lim.v1_max), 1.0);
  const double d = s.distance[p.choice][c];
  Outcome o;
  o.verdict = Verdict::Legal;
  o.dt = corrected(player, s, d / v);
  o.wear_delta = s.wear_fixed[p.choice][c] + s.wear_per_v2[p.choice][c] * v * v;
  o.next = moved(p, s, c, o.dt, static_cast<int16_t>(std::lround(v * 100.0)), o.wear_delta, l_next);
  return o;
}

int RacingGame::legal_actions(int32_t* out) const {
  const Model& m = *model_;
  const PlayerState& p = players_[static_cast<size_t>(current_player())];
  const Section& s = m.section(p.step);
  const int forced = m.forced_choice(current_player(), p.step);
  int n = 0;
  // A committed choice first; when it has no legal move, every choice.
  for (int pass = forced >= 0 ? 0 : 1; pass < 2 && n == 0; ++pass) {
    for (int c = 0; c < m.choices; ++c) {
      int8_t l = 0;
      if ((pass == 0 && c != forced) || !lane_allowed(p, s, c, &l)) continue;
      const Limits lim = limits(p, s, c);
      for (int band = 0; band < m.bands; ++band)
        if (evaluate_lane(to_move_, c, band, lim, l).legal()) out[n++] = c * m.bands + band;
    }
  }
  if (n > 0) return n;
  for (int c = 0; c < m.choices; ++c) {
    int8_t l = 0;
    if (lane_allowed(p, s, c, &l)) out[n++] = c * m.bands;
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

double RacingGame::objective_time(int i) const {
  const PlayerState& p = players_[static_cast<size_t>(i)];
  return p.time_cs / 100.0 + model_->params.lane_change_margin_s * p.choice_changes;
}

double RacingGame::score(int player) const {
  double times[kMaxPlayers];
  for (int j = 0; j < n_; ++j) times[j] = objective_time(j);
  return team_score(player, times, model_->team, n_, model_->params.zeta);
}

void RacingGame::returns(double* out) const {
  const Model& m = *model_;
  double times[kMaxPlayers];
  for (int j = 0; j < n_; ++j) times[j] = objective_time(j);
  for (int i = 0; i < n_; ++i) {
    int team_size = 0;
    for (int j = 0; j < n_; ++j) team_size += m.team[j] == m.team[i];
    const double weight = 1.0 + m.params.zeta * (team_size - 1);
    out[i] = -team_score(i, times, m.team, n_, m.params.zeta) / (weight * m.params.time_scale_s);
  }
}

}  // namespace pitwall::racing
