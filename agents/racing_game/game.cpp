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
  // As the referee: illegal only when the count grew beyond L on a straight.
  return lane_changes_legal(l, s.next_straight, model_->lane_limit) || l <= p.lane_changes;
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
  const PlayerState& p = players_[static_cast<size_t>(to_move_)];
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
  players_[static_cast<size_t>(to_move_)] = o.next;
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

// ---- make_game ----

namespace {

int abs_checkpoint(const proto::KartState& k, int tau) {
  return static_cast<int>(k.lap()) * tau + static_cast<int>(k.checkpoint());
}

double passage_time(const proto::KartState& k) {
  const int c = static_cast<int>(k.checkpoint());
  if (c < k.checkpoint_times_size() && k.checkpoint_times(c) >= 0.0) return k.checkpoint_times(c);
  return 0.0;
}

}  // namespace

RacingGame make_game(const proto::WorldState& state, const Track& track, const proto::RaceConfig& config, int ego,
                     const GameParams& params) {
  if (ego < 0 || ego >= state.karts_size()) throw std::invalid_argument("make_game: no kart " + std::to_string(ego));
  if (params.horizon < 1 || params.horizon + 2 * params.others_checkpoints > kMaxSteps)
    throw std::invalid_argument("make_game: horizon + 2 * others_checkpoints must be in [1, 32]");
  if (!(params.band_width > 0.0) || !(params.band_max > params.band_min) || params.band_min <= 0.0)
    throw std::invalid_argument("make_game: bands need 0 < band_min < band_max and band_width > 0");
  if (!(params.time_scale_s > 0.0)) throw std::invalid_argument("make_game: time_scale_s must be > 0");
  const int tau = track.num_checkpoints();
  if (track.num_lanes() > kMaxLanes) throw std::invalid_argument("make_game: more than 6 lanes");

  auto model = std::make_shared<Model>();
  Model& m = *model;
  m.params = params;
  m.tau = tau;
  const auto& ph = config.physics();
  m.accel = ph.max_accel();
  m.brake = ph.max_brake();
  m.v_max = ph.top_speed();
  m.a_max = ph.max_g() * 9.81;
  m.a_min = ph.min_g() * 9.81;
  m.lane_limit = config.rules().has_lane_change_limit() ? static_cast<int>(config.rules().lane_change_limit())
                                                        : track.lane_change_limit();
  m.lane_limit = std::max(0, m.lane_limit - std::max(0, params.lane_change_reserve));
  m.collision_window_cs = static_cast<int32_t>(std::lround(params.collision_window_s * 100.0));
  m.lanes = track.num_lanes();
  const double top = std::min(params.band_max, m.v_max);
  if (!(top > params.band_min)) throw std::invalid_argument("make_game: band_min must be below the top speed");
  m.bands = static_cast<int>(std::ceil((top - params.band_min) / params.band_width - 1e-9));
  if (m.bands > kMaxBands) throw std::invalid_argument("make_game: more than 16 speed bands");
  for (int b = 0; b < m.bands; ++b) {
    const double lo = params.band_min + b * params.band_width;
    const double hi = std::min(lo + params.band_width, top);
    m.band_cms[b] = static_cast<int16_t>(std::lround(50.0 * (lo + hi)));
    m.band_v[b] = m.band_cms[b] / 100.0;
    m.band_v2[b] = m.band_v[b] * m.band_v[b];
  }
  m.actions = m.lanes * m.bands;

  const auto& me = state.karts(ego);
  m.ego_abs = abs_checkpoint(me, tau);
  m.ego_passed = static_cast<int>(me.passed());
  m.time0 = passage_time(me);
  const int finish_abs = static_cast<int>(config.laps()) * tau;
  m.final_step = std::max(1, std::min(params.horizon, finish_abs - m.ego_abs));

  // Who is in the game.
  struct Candidate {
    int kart;
    int step;
    double gap;
  };
  std::vector<Candidate> others;
  for (int j = 0; j < state.karts_size(); ++j) {
    if (j == ego) continue;
    const auto& k = state.karts(j);
    if (k.finished() || k.dnf()) continue;
    const int step = abs_checkpoint(k, tau) - m.ego_abs;
    if (std::abs(step) > params.others_checkpoints || step >= m.final_step) continue;
    const double gap = track.signed_gap(me.s(), k.s());
    if (params.others_radius_m > 0.0 && std::abs(gap) > params.others_radius_m) continue;
    others.push_back({j, step, gap});
  }
  if (others.size() > static_cast<size_t>(kMaxPlayers - 1)) {
    std::stable_sort(others.begin(), others.end(),
                     [](const Candidate& a, const Candidate& b) { return std::abs(a.gap) < std::abs(b.gap); });
    others.resize(static_cast<size_t>(kMaxPlayers - 1));
    std::stable_sort(others.begin(), others.end(),
                     [](const Candidate& a, const Candidate& b) { return a.kart < b.kart; });
  }

  auto initial = [&](const proto::KartState& k, int step) {
    PlayerState p;
    p.step = static_cast<int16_t>(step);
    p.time_cs = static_cast<int32_t>(std::lround((passage_time(k) - m.time0) * 100.0));
    const double v = std::clamp(k.speed(), 0.0, m.v_max);
    if (v < params.band_min) {
      p.speed_cms = static_cast<int16_t>(std::lround(v * 100.0));
    } else {
      const int b = std::min(m.bands - 1, static_cast<int>((v - params.band_min) / params.band_width));
      p.speed_cms = m.band_cms[b];
    }
    p.wear = static_cast<int16_t>(std::clamp<long>(std::lround(k.wear() * 10000.0), 0, 10000));
    p.lane = static_cast<int8_t>(std::clamp(static_cast<int>(k.lane()), 0, m.lanes - 1));
    p.lane_changes = static_cast<int8_t>(std::min<uint32_t>(k.lane_changes(), 100));
    return p;
  };

  std::vector<PlayerState> players;
  players.push_back(initial(me, 0));
  m.kart[0] = ego;
  m.team[0] = static_cast<int>(me.team());
  m.first_step = 0;
  for (const auto& c : others) {
    const size_t i = players.size();
    players.push_back(initial(state.karts(c.kart), c.step));
    m.kart[i] = c.kart;
    m.team[i] = static_cast<int>(state.karts(c.kart).team());
    m.first_step = std::min(m.first_step, c.step);
  }
  m.num_players = static_cast<int>(players.size());

  for (int step = m.first_step; step < m.final_step; ++step) {
    Section& s = m.sections[step - m.first_step];
    const int k = ((m.ego_abs + step) % tau + tau) % tau;
    const Checkpoint& cp = track.checkpoint(k);
    s.checkpoint = k;
    s.straight = track.is_straight(k);
    s.next_straight = track.is_straight(k + 1);
    for (int a = 0; a < m.lanes; ++a) {
      s.radius[a] = s.straight ? 0.0 : cp.lane_radius[static_cast<size_t>(a)];
      for (int b = 0; b < m.lanes; ++b) {
        const double d = section_distance(track, k, a, b);
        s.distance[a][b] = d;
        if (s.straight) {
          s.wear_fixed[a][b] = wear_update(true, d, 0.0, 0.0, 0.0, params.wear_straight, params.wear_curve);
        } else {
          // de = 2 d L_curve v1^2 / (r_k + r_{k+1}) = wear_per_v2 * v1^2.
          s.wear_per_v2[a][b] =
              wear_update(false, d, 1.0, cp.lane_radius[static_cast<size_t>(a)], cp.lane_radius[static_cast<size_t>(b)],
                          params.wear_straight, params.wear_curve);
        }
      }
    }
  }
  return RacingGame(std::move(model), players);
}

}  // namespace pitwall::racing
