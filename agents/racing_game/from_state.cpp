#include "agents/racing_game/from_state.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/raceline.h"
#include "common/rules.h"

namespace pitwall::racing {
namespace {

int abs_checkpoint(const proto::KartState& k, int tau) {
  return static_cast<int>(k.lap()) * tau + static_cast<int>(k.checkpoint());
}

double passage_time(const proto::KartState& k) {
  const uint32_t c = k.checkpoint();  // unsigned: a huge index is out of range, never negative
  if (c < static_cast<uint32_t>(k.checkpoint_times_size()) && k.checkpoint_times(static_cast<int>(c)) >= 0.0)
    return k.checkpoint_times(static_cast<int>(c));
  return 0.0;
}

void check(const GameParams& params, const Track& track) {
  if (params.horizon < 1 || params.horizon + 2 * params.others_checkpoints > kMaxSteps)
    throw std::invalid_argument("make_game: horizon + 2 * others_checkpoints must be in [1, 32]");
  if (!(params.band_width > 0.0) || !(params.band_max > params.band_min) || params.band_min <= 0.0)
    throw std::invalid_argument("make_game: bands need 0 < band_min < band_max and band_width > 0");
  if (!(params.time_scale_s > 0.0)) throw std::invalid_argument("make_game: time_scale_s must be > 0");
  if (track.num_lanes() > kMaxLanes) throw std::invalid_argument("make_game: more than 6 lanes");
  if (!(params.grip_margin > 0.0 && params.grip_margin <= 1.0) ||
      !(params.brake_margin > 0.0 && params.brake_margin <= 1.0))
    throw std::invalid_argument("make_game: grip_margin and brake_margin must be in (0, 1]");
  if (params.lane_change_margin_s < 0.0) throw std::invalid_argument("make_game: lane_change_margin_s must be >= 0");
}

// The race's constants: physics, the lane-change limit, lanes and speed bands.
void set_constants(Model& m, const Track& track, const proto::RaceConfig& config, const GameParams& params) {
  m.params = params;
  m.tau = track.num_checkpoints();
  const auto& ph = config.physics();
  m.accel = ph.max_accel();
  m.brake = params.brake_margin * ph.max_brake();
  m.v_max = ph.top_speed();
  // The grip the low level uses: grip_margin of lateral_limit(wear), whose
  // ends are max_g and min_g (common/raceline.h: lateral_limit_at).
  m.a_max = params.grip_margin * lateral_limit_at(ph, 0.0);
  m.a_min = params.grip_margin * lateral_limit_at(ph, 1.0);
  m.line_lane_limit = lane_change_limit(track, config);
  m.lane_limit = std::max(0, m.line_lane_limit - std::max(0, params.lane_change_reserve));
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
  m.choices = m.lanes;
  m.actions = m.choices * m.bands;
}

struct Candidate {
  int kart;
  int step;
  double gap;
};

// The others in the game, in kart order (the nearest kMaxPlayers - 1 when more).
std::vector<Candidate> others_in_game(const proto::WorldState& state, const Track& track, const Model& m, int ego) {
  const GameParams& params = m.params;
  const auto& me = state.karts(ego);
  std::vector<Candidate> others;
  for (int j = 0; j < state.karts_size(); ++j) {
    if (j == ego) continue;
    const auto& k = state.karts(j);
    if (k.finished() || k.dnf()) continue;
    const int step = abs_checkpoint(k, m.tau) - m.ego_abs;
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
  return others;
}

// A player's starting state from its kart's.
PlayerState initial_state(const Model& m, const proto::KartState& k, int step) {
  const GameParams& params = m.params;
  PlayerState p;
  p.step = static_cast<int16_t>(step);
  p.time_cs = static_cast<int32_t>(std::lround((passage_time(k) - m.time0) * 100.0));
  // Indices from checked numbers only (a NaN speed must not pick a band).
  const double v = std::isfinite(k.speed()) ? std::clamp(k.speed(), 0.0, m.v_max) : 0.0;
  if (v < params.band_min) {
    p.speed_cms = static_cast<int16_t>(std::lround(v * 100.0));
  } else {
    const int b = std::clamp(static_cast<int>((v - params.band_min) / params.band_width), 0, m.bands - 1);
    p.speed_cms = m.band_cms[b];
  }
  p.wear = static_cast<int16_t>(std::clamp<long>(std::lround(k.wear() * 10000.0), 0, 10000));
  p.lane = static_cast<int8_t>(std::clamp(static_cast<int>(k.lane()), 0, m.lanes - 1));
  p.lane_changes = static_cast<int8_t>(std::min<uint32_t>(k.lane_changes(), 100));
  p.choice = p.lane;
  return p;
}

// The racing line over the section from checkpoint k: its length, the
// radius whose v* is the line's mean speed over the section at the grip
// limit (harmonic in sqrt(r) over the stations, r capped at r_cap where the
// top speed binds), and its tightest radius over the first metres (the
// entry limit). A station's curvature is the largest of it and its
// neighbours (a kart's length), as the low level's profiles take it.
struct LineSection {
  double length = 0.0;
  double radius = 0.0;
  double entry_radius = 0.0;
};
LineSection line_section(const Track& track, const RacingLine& line, int k, double r_cap) {
  const Checkpoint& cp = track.checkpoint(k);
  const int first = static_cast<int>(std::floor(cp.s / line.spacing()));
  const int count = std::max(1, static_cast<int>(std::lround(cp.length / line.spacing())));
  const auto radius_at = [&](int i) {
    const double kappa = std::max({std::abs(line.station(i - 1).curvature), std::abs(line.station(i).curvature),
                                   std::abs(line.station(i + 1).curvature)});
    return kappa > 1.0 / r_cap ? 1.0 / kappa : r_cap;
  };
  LineSection out;
  double slowness = 0.0;  // sum of d_i / sqrt(r_i)
  out.entry_radius = r_cap;
  for (int i = first; i < first + count; ++i) {
    const RacingLine::Station &a = line.station(i), &b = line.station(i + 1);
    const double d = std::hypot(b.x - a.x, b.y - a.y), r = radius_at(i);
    out.length += d;
    slowness += d / std::sqrt(r);
    if (i < first + 3) out.entry_radius = std::min(out.entry_radius, r);
  }
  out.radius = slowness > 0.0 ? std::pow(out.length / slowness, 2.0) : r_cap;
  return out;
}

// Lateral choice c's offset, referee lane, radii and length on section k.
struct ChoicePath {
  double offset_start = 0.0, offset_end = 0.0, radius = 0.0, entry_radius = 0.0, length = 0.0;
  int end_lane = 0;
};
ChoicePath choice_path(const Model& m, const Track& track, const RacingLine* line, int k, int c) {
  const Checkpoint& cp = track.checkpoint(k);
  ChoicePath p;
  if (c == m.racing_line) {
    // Above this radius the top speed binds at the lowest grip.
    const double r_cap = m.v_max * m.v_max / std::max(m.a_min, 1e-3);
    const LineSection ls = line_section(track, *line, k, r_cap);
    p.offset_start = line->offset_at(cp.s);
    p.offset_end = line->offset_at(track.checkpoint(k + 1).s);
    p.radius = track.is_straight(k) ? 0.0 : ls.radius;
    p.entry_radius = track.is_straight(k) ? 0.0 : ls.entry_radius;
    p.length = ls.length;
    p.end_lane = track.lane_at(p.offset_end);
    return p;
  }
  p.offset_start = p.offset_end = track.lane_offset(c);
  p.radius = p.entry_radius = track.is_straight(k) ? 0.0 : cp.lane_radius[static_cast<size_t>(c)];
  p.length = track.is_straight(k) ? cp.length : p.radius * std::abs(cp.angle);
  p.end_lane = c;
  return p;
}

// Section k's distance from choice a to b: eq. dist_calc between lanes; with
// the racing line, the straight's hypotenuse over the lateral move, or the
// mean of the two paths' lengths in a curve (dist_calc's form).
double choice_distance(const Track& track, int k, int a, int b, const ChoicePath& pa, const ChoicePath& pb, int lanes) {
  if (a < lanes && b < lanes) return section_distance(track, k, a, b);
  if (track.is_straight(k)) {
    const double w = pb.offset_end - pa.offset_start, len = track.checkpoint(k).length;
    return std::sqrt(w * w + len * len);
  }
  return 0.5 * (pa.length + pb.length);
}

// The sections from the first player's checkpoint to the final one.
void set_sections(Model& m, const Track& track, const RacingLine* line) {
  const GameParams& params = m.params;
  for (int step = m.first_step; step < m.final_step; ++step) {
    Section& s = m.sections[step - m.first_step];
    const int k = ((m.ego_abs + step) % m.tau + m.tau) % m.tau;
    s.checkpoint = k;
    s.straight = track.is_straight(k);
    s.next_straight = track.is_straight(k + 1);
    ChoicePath path[kMaxChoices];
    for (int c = 0; c < m.choices; ++c) {
      path[c] = choice_path(m, track, line, k, c);
      s.radius[c] = path[c].radius;
      s.end_lane[c] = static_cast<int8_t>(path[c].end_lane);
      s.next_radius[c] = choice_path(m, track, line, k + 1, c).entry_radius;
    }
    for (int a = 0; a < m.choices; ++a) {
      for (int b = 0; b < m.choices; ++b) {
        const double d = choice_distance(track, k, a, b, path[a], path[b], m.lanes);
        s.distance[a][b] = d;
        if (s.straight) {
          s.wear_fixed[a][b] = wear_update(true, d, 0.0, 0.0, 0.0, params.wear_straight, params.wear_curve);
        } else {
          // de = 2 d L_curve v1^2 / (r_k + r_{k+1}) = wear_per_v2 * v1^2.
          s.wear_per_v2[a][b] =
              wear_update(false, d, 1.0, path[a].radius, path[b].radius, params.wear_straight, params.wear_curve);
        }
      }
    }
  }
}

// The ego's commitments (its starting choice and the forced moves) and its
// section time corrections.
void set_ego_start(Model& m, PlayerState& ego, const EgoStart& start) {
  if (start.choice >= 0 && start.choice < m.choices) ego.choice = static_cast<int8_t>(start.choice);
  for (size_t i = 0; i < start.forced.size() && i < static_cast<size_t>(kMaxSteps); ++i)
    if (start.forced[i] >= 0 && start.forced[i] < m.choices) m.committed[i] = static_cast<int8_t>(start.forced[i] + 1);
  for (int step = m.first_step; step < m.final_step; ++step) {
    Section& s = m.sections[step - m.first_step];
    if (static_cast<size_t>(s.checkpoint) < start.correction_s.size())
      s.ego_correction_s = start.correction_s[static_cast<size_t>(s.checkpoint)];
  }
}

}  // namespace

RacingGame make_game(const proto::WorldState& state, const Track& track, const proto::RaceConfig& config, int ego,
                     const GameParams& params, const RacingLine* line, const EgoStart& start) {
  if (ego < 0 || ego >= state.karts_size()) throw std::invalid_argument("make_game: no kart " + std::to_string(ego));
  check(params, track);
  auto model = std::make_shared<Model>();
  Model& m = *model;
  set_constants(m, track, config, params);
  if (line != nullptr && line->size() > 0) {
    m.racing_line = m.lanes;
    m.choices = m.lanes + 1;
    m.actions = m.choices * m.bands;
  }
  const auto& me = state.karts(ego);
  m.ego_abs = abs_checkpoint(me, m.tau);
  m.ego_passed = static_cast<int>(me.passed());
  m.time0 = passage_time(me);
  const int finish_abs = static_cast<int>(config.laps()) * m.tau;
  m.final_step = std::max(1, std::min(params.horizon, finish_abs - m.ego_abs));

  std::vector<PlayerState> players{initial_state(m, me, 0)};
  m.kart[0] = ego;
  m.team[0] = static_cast<int>(me.team());
  m.first_step = 0;
  for (const Candidate& c : others_in_game(state, track, m, ego)) {
    const size_t i = players.size();
    players.push_back(initial_state(m, state.karts(c.kart), c.step));
    m.kart[i] = c.kart;
    m.team[i] = static_cast<int>(state.karts(c.kart).team());
    m.first_step = std::min(m.first_step, c.step);
  }
  m.num_players = static_cast<int>(players.size());
  set_sections(m, track, line);
  set_ego_start(m, players[0], start);
  return RacingGame(std::move(model), players);
}

}  // namespace pitwall::racing
