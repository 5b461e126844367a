// The paper's high-level discrete racing game (section "High-Level Tactical
// Planner"), a turn-based game for agents/mcts.
//
// Per player i the state at its last passed checkpoint k is (a_k lane,
// v_k speed, l_k recent lane changes, e_k tyre wear x 10000, t_k time in
// centiseconds) as small integers; a game is at most 8 players of 16 bytes
// plus a pointer to the immutable tables (Model) built once per plan.
//
// Action = (target lane a_{k+1}, target speed band) for the next checkpoint,
// id = lane * bands + band; bands cover [band_min, band_max] in steps of
// band_width (6..15 m/s by 1 m/s: 9 bands, 36 actions with 4 lanes; 2 m/s
// gives 5 bands and 20 actions); the band's speed is its midpoint.
//
// Equations (d: eq. dist_calc; v*: the grip limit; dt: eq. time_update; de:
// the wear update) are free functions below, used by the game and tested on
// their own. Ruled out: an (L+1)-th lane change on a straight (the referee's
// counter, common/rules.h), a target speed above v*, a speed change that
// does not fit in d with accelerations a and b, the fourth case of
// time_update (already above v* and no room to brake to it and then to the
// target), and a lane already taken at that checkpoint by another player who
// arrived there within the collision window.
//
// Turn order: the player with the smallest checkpoint counter moves, then
// the smallest time, then the higher speed, then the lower player index, so
// the game is resolved one checkpoint at a time and at each checkpoint the
// leader commits first. Terminal: every player reached the final checkpoint
// (horizon checkpoints after the ego's). Returns: the paper's team objective
// (see team_score), negated and divided by (1 + zeta(|mu| - 1)) time_scale_s.
//
// The game knows no wire format: racing_game/from_state.h builds one from a
// race's WorldState.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/track.h"

namespace pitwall::racing {

inline constexpr int kMaxPlayers = 8;
inline constexpr int kMaxLanes = 6;
// Lateral choices: the track's lanes and, when the game has one, the racing
// line (choice index = the number of lanes).
inline constexpr int kMaxChoices = kMaxLanes + 1;
inline constexpr int kMaxBands = 16;
inline constexpr int kMaxSteps = 32;  // game sections: horizon + the others' spread

struct GameParams {
  int horizon = 8;                  // the "final" checkpoint is this many after the ego's
  double band_min = 6.0;            // m/s
  double band_max = 15.0;           // m/s (top speed caps it further)
  double band_width = 1.0;          // m/s
  double zeta = 0.75;               // team weight
  double collision_window_s = 0.1;  // same lane at a checkpoint closer than this in time: ruled out
  int others_checkpoints = 1;       // others within this many checkpoints of the ego are in the game
  double others_radius_m = 0.0;     // > 0: and within this distance along the track
  double wear_straight = 1e-5;      // L_straight, wear per metre
  double wear_curve = 1e-5;         // L_curve, wear per metre per m/s^2 of lateral acceleration
  double time_scale_s = 1.0;        // returns are score / time_scale_s (see RacingGame::returns)
  // The game's neutral values; the tactical planner's own defaults are in its
  // parameter table (agents/controllers/mcts_planner.cpp).
  int lane_change_reserve = 0;  // plan with at most L - reserve changes per straight (tracking margin)
  int max_lane_step = 0;        // > 0: at most this many lanes sideways per section (0: any)
  // What the low level can drive (the game's neutral values are the paper's):
  // the fraction of the lateral grip limit and of the braking limit its speed
  // targets use, and the entry limit: the speed at a checkpoint is at most the
  // v* of the section it starts as well as of the one it ends (a kart cannot
  // enter a corner faster than it can drive it and brake inside).
  double grip_margin = 1.0;
  double brake_margin = 1.0;
  bool entry_limit = false;
  // Hysteresis: each change of lateral choice costs this many seconds in the
  // objective, so a change must gain more than it over keeping the lane.
  double lane_change_margin_s = 0.0;
};

// ---- The equations (SI units, doubles). ----

// eq. dist_calc for section k from lane a to lane b: straight
// sqrt(lane_distance(a, b)^2 + upsilon_k^2), curve (r_k + r_{k+1})/2 |theta_k|
// with both radii of section k (cp(k).lane_radius[a], cp(k).lane_radius[b]).
double section_distance(const Track& track, int k, int a, int b);

// v* = min(sqrt((a_max - (a_max - a_min) e) r), v_max) on a curve, v_max on a straight.
double v_star(bool straight, double lane_radius, double wear, double a_max, double a_min, double v_max);

enum class TimeCase : uint8_t {
  Cruise = 1,       // v* >= v0: accelerate to v*, cruise, brake to v1
  BrakeCruise = 2,  // v* < v0: brake to v*, cruise, brake to v1
  Peak = 3,         // v* >= v0, no room to reach v*: accelerate to the peak, brake to v1
  NoRoom = 4,       // v* < v0 and no room to brake to v* and then to v1: ruled out
  AboveVStar = 5,   // v1 > v*: ruled out
  CannotReach = 6,  // v1 not reachable from v0 within d with a (or b): ruled out
};
struct TimeUpdate {
  TimeCase kind = TimeCase::NoRoom;
  double dt = 0.0;  // seconds, when legal
  bool legal() const { return kind == TimeCase::Cruise || kind == TimeCase::BrakeCruise || kind == TimeCase::Peak; }
};
// eq. time_update with maximum acceleration a and braking b.
TimeUpdate time_update(double d, double v0, double v1, double vstar, double a, double b);

// Wear update: straight d L_straight; curve 2 d L_curve v1^2 / (r_k + r_{k+1}).
double wear_update(bool straight, double d, double v1, double r_k, double r_k1, double l_straight, double l_curve);

// The paper's objective for player i (to minimise), eq. gen_obj on the game's
// times: t_i + zeta sum_{k in mu \ i} t_k
//        - (1 + zeta(|mu| - 1)) sum_{j not in mu} t_j / (|N| - |mu|),
// where mu is i's team among the n players; the last term is 0 without
// opponents. Every sum is computed afresh for each i.
double team_score(int i, const double* times, const int* teams, int n, double zeta);

// ---- The game. ----

struct PlayerState {
  int32_t time_cs = 0;        // t_k, centiseconds from the ego's passage of its last checkpoint
  int16_t step = 0;           // checkpoints passed relative to the ego's last one (0 = ego's)
  int16_t speed_cms = 0;      // v_k, cm/s (a band's midpoint, or the measured speed below the bands)
  int16_t wear = 0;           // e_k x 10000
  int8_t lane = 0;            // a_k: the referee's lane at the checkpoint (Track::lane_at of the offset)
  int8_t lane_changes = 0;    // l_k
  int8_t choice = 0;          // lateral choice: a lane, or the racing line (Model::racing_line)
  int8_t choice_changes = 0;  // changes of choice so far (hysteresis, GameParams::lane_change_margin_s)
};
static_assert(sizeof(PlayerState) <= 16);

// One section of the game: from game checkpoint `step` to step + 1. Arrays
// are indexed by lateral choice (lanes, then the racing line when present).
struct Section {
  int checkpoint = 0;                    // track index k
  bool straight = true;                  // y(k)
  bool next_straight = true;             // y(k + 1)
  double radius[kMaxChoices] = {};       // r_k of each choice (0 on straights; the line: its mean-speed radius)
  double next_radius[kMaxChoices] = {};  // the entry radius on section k + 1 (the entry limit; lanes: r_{k+1})
  int8_t end_lane[kMaxChoices] = {};     // the referee's lane of each choice at checkpoint k + 1
  double distance[kMaxChoices][kMaxChoices] = {};     // d from choice a to choice b
  double wear_per_v2[kMaxChoices][kMaxChoices] = {};  // curve: 2 d L_curve / (r_k + r_{k+1}); straight: 0
  double wear_fixed[kMaxChoices][kMaxChoices] = {};   // straight: d L_straight; curve: 0
  // Added to the ego's (player 0's) time of this section, whatever its move:
  // what its own low level took here beyond the equations, learned from its
  // passages (racing_game/section_times.h); 0 is the paper's model.
  double ego_correction_s = 0.0;
};

struct Model {
  GameParams params;
  int num_players = 0;
  int lanes = 0;
  int choices = 0;       // lanes, + 1 with the racing line
  int racing_line = -1;  // the racing line's choice index (= lanes), -1 without one
  int bands = 0;
  int actions = 0;
  int16_t band_cms[kMaxBands] = {};  // band midpoints, cm/s
  double band_v[kMaxBands] = {};     // the same in m/s, and squared
  double band_v2[kMaxBands] = {};
  double accel = 7.0, brake = 16.0, v_max = 15.0, a_max = 19.62, a_min = 4.905;
  int lane_limit = 3;
  int line_lane_limit = 3;  // staying on the racing line: the race's L (the line itself needs no reserve)
  int32_t collision_window_cs = 10;
  int first_step = 0;           // smallest starting step of any player (<= 0)
  int final_step = 8;           // the final checkpoint, relative to the ego's
  Section sections[kMaxSteps];  // indexed by step - first_step
  // The ego's committed choices: committed[step] = 1 + the choice of the
  // ego's move from `step` (the plan in force until this plan takes over
  // already drives it there); 0 is free.
  int8_t committed[kMaxSteps] = {};
  int team[kMaxPlayers] = {};
  int kart[kMaxPlayers] = {};  // index into WorldState.karts / config.karts
  // Where the game sits in the race (for plans): the ego's lap-aware
  // checkpoint number (lap * tau + checkpoint), its `passed` counter and the
  // race time at which it passed its last checkpoint (game time 0).
  int ego_abs = 0;
  int ego_passed = 0;
  double time0 = 0.0;
  int tau = 1;

  const Section& section(int step) const { return sections[step - first_step]; }
  int forced_choice(int player, int step) const {
    return player == 0 && step >= 0 && step < kMaxSteps ? committed[step] - 1 : -1;
  }
  double band_speed(int band) const { return band_cms[band] / 100.0; }
};

// Why an action is legal or not (for tests and diagnostics).
enum class Verdict : uint8_t { Legal, LaneChangeLimit, AboveVStar, CannotReach, NoRoom, Collision };

struct Outcome {
  Verdict verdict = Verdict::Legal;
  TimeCase time_case = TimeCase::Cruise;
  double dt = 0.0;          // s
  double wear_delta = 0.0;  // proportion
  PlayerState next;         // the player's state after the action (when legal)
  bool legal() const { return verdict == Verdict::Legal; }
};

class RacingGame {
 public:
  static constexpr int kMaxActions = kMaxChoices * kMaxBands;

  RacingGame() = default;
  // Players' starting states; teams and the rest are in the model.
  RacingGame(std::shared_ptr<const Model> model, const std::vector<PlayerState>& players);

  int num_players() const { return n_; }
  int current_player() const { return to_move_; }
  bool terminal() const { return to_move_ < 0; }
  // The legal actions of the player to move. When the rules leave none (worn
  // tyres before a tight corner, or arriving too fast to brake), the
  // fallback: every lane the lane-change rule allows, at the lowest band,
  // driven at min(band speed, v*) (see fallback()), so play always goes on.
  int legal_actions(int32_t* out) const;
  void apply(int32_t action);
  void returns(double* out) const;
  // Uniform over the legal actions: candidates are the (lane, band) pairs
  // that pass the lane rule, v* and the speed-change reach (cheap tests, a
  // superset of the legal set); one is drawn uniformly and kept if
  // evaluate() finds it legal (rejection keeps the draw exactly uniform over
  // the legal set); after 16 misses, enumeration (which also covers the
  // fallback when nothing is legal).
  template <class R>
  int32_t random_action(R& rng, int32_t* buf) const {
    const Model& m = *model_;
    const PlayerState& p = players_[static_cast<size_t>(current_player())];
    const Section& s = m.section(p.step);
    const int forced = m.forced_choice(current_player(), p.step);
    const double v0 = p.speed_cms / 100.0;
    int lo[kMaxChoices], count[kMaxChoices], total = 0;
    for (int c = 0; c < m.choices; ++c) {
      int8_t l = 0;
      lo[c] = 0;
      count[c] = 0;
      if ((forced >= 0 && c != forced) || !lane_allowed(p, s, c, &l)) continue;
      const Limits lim = limits(p, s, c);
      const double d = s.distance[p.choice][c];
      const double up2 = v0 * v0 + 2.0 * m.accel * d + 1e-6, down2 = v0 * v0 - 2.0 * m.brake * d - 1e-6;
      int first = -1, last = -2;
      for (int b = 0; b < m.bands; ++b) {
        if (m.band_v[b] > lim.v1_max + 1e-9 || m.band_v2[b] > up2 || m.band_v2[b] < down2) continue;
        if (first < 0) first = b;
        last = b;
      }
      if (first >= 0) {
        lo[c] = first;
        count[c] = last - first + 1;
        total += count[c];
      }
    }
    if (total > 0) {
      for (int tries = 0; tries < 16; ++tries) {
        int k = static_cast<int>(rng.below(static_cast<uint32_t>(total)));
        int c = 0;
        while (k >= count[c]) k -= count[c++];
        const int32_t a = c * m.bands + lo[c] + k;
        int8_t l = 0;
        lane_allowed(p, s, c, &l);
        const Outcome o = evaluate_lane(to_move_, c, lo[c] + k, limits(p, s, c), l);
        if (o.legal()) {
          cached_action_ = a;  // apply(a) reuses it
          cached_ = o;
          return a;
        }
      }
    }
    const int n = legal_actions(buf);
    return buf[rng.below(static_cast<uint32_t>(n))];
  }

  // The rules and equations applied to player i taking `action` now.
  Outcome evaluate(int player, int32_t action) const;
  // The fallback move (used only when no action is legal).
  Outcome fallback(int player, int32_t action) const;
  // The paper's objective (seconds, to minimise) of player i from the times
  // now (meaningful at terminal states).
  double score(int player) const;

  const PlayerState& player(int i) const { return players_[static_cast<size_t>(i)]; }
  const Model& model() const { return *model_; }
  // The action's lateral choice (a lane, or Model::racing_line).
  int lane_of(int32_t action) const { return action / model_->bands; }
  int band_of(int32_t action) const { return action % model_->bands; }

 private:
  // The speed limits of a move from p's choice to choice c on section s: v*
  // of the section (the tighter of the two paths in a curve), and the highest
  // speed at its end (v*, and with the entry limit the next section's v*).
  struct Limits {
    double vs = 0.0;
    double v1_max = 0.0;
  };
  Limits limits(const PlayerState& p, const Section& s, int c) const;
  // The lane-change rule on the referee's lanes (and max_lane_step).
  bool lane_allowed(const PlayerState& p, const Section& s, int c, int8_t* l_out) const;
  // evaluate() after the lane rule passed.
  Outcome evaluate_lane(int player, int c, int band, const Limits& lim, int8_t l_next) const;
  // The player's time in the objective: its game time plus the hysteresis charge.
  double objective_time(int i) const;
  void update_turn();

  std::shared_ptr<const Model> model_;
  // The outcome random_action() found for the player to move (a cache, not
  // state: apply() uses it only for that same action, then clears it).
  mutable Outcome cached_;
  mutable int32_t cached_action_ = -1;
  std::array<PlayerState, kMaxPlayers> players_{};
  int8_t n_ = 0;
  int8_t to_move_ = -1;
};

}  // namespace pitwall::racing
