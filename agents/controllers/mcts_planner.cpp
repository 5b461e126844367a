#include "agents/controllers/mcts_planner.h"

#include <algorithm>

#include "agents/controllers/sources.h"
#include "agents/parts/plan_reader.h"
#include "agents/racing_game/from_state.h"

namespace pitwall {

namespace {

// The table, its defaults those of the game and the search.
PartSpec planner_spec(const racing::GameParams& g, const racing::SearchParams& s) {
  return {"planner",
          "mcts",
          "the paper's discrete racing game around the ego, solved by max^n MCTS; waypoints per checkpoint",
          {{"iterations", num(static_cast<double>(s.iterations)), "search budget in lockstep (deterministic)"},
           {"time_budget_s", "0.9/planner_hz", "search budget in real time, s (at most 0.9)"},
           {"seed", "race seed", "mixed with the tick and the kart"},
           {"zeta", num(g.zeta), "team weight of the objective"},
           {"horizon", num(g.horizon), "checkpoints planned ahead of the ego"},
           {"band_width", num(g.band_width), "speed band width, m/s"},
           {"band_min", num(g.band_min), "lowest speed band, m/s"},
           {"band_max", num(g.band_max), "highest speed band, m/s (top speed caps it)"},
           {"collision_window_s", num(g.collision_window_s), "same lane at a checkpoint closer in time: ruled out"},
           {"others_checkpoints", num(g.others_checkpoints), "others within this many checkpoints are in the game"},
           {"others_radius_m", num(g.others_radius_m), "> 0: and within this distance along the track"},
           {"exploration", num(s.exploration), "UCT exploration constant"},
           {"time_scale_s", num(g.time_scale_s), "returns are the objective over this"},
           {"max_nodes", num(static_cast<double>(s.max_nodes)), "search tree size cap"},
           {"min_pv_visits", num(s.min_pv_visits), "principal-variation moves with fewer visits are continued"},
           {"wear_straight", num(g.wear_straight), "tyre wear per m on straights"},
           {"wear_curve", num(g.wear_curve), "tyre wear per m per m/s^2 in curves"},
           // The planner departs from the game's neutral 0 here: a change counted
           // early or late by the referee (a kart crossing a checkpoint
           // mid-manoeuvre) stays legal, and the referee never reads an
           // intermediate lane of a multi-lane jump as an extra change.
           {"lane_change_reserve", "1", "plan with at most L - this many changes per straight"},
           {"max_lane_step", "1", "at most this many lanes sideways per section (0: any)"},
           // What the kart can drive (docs/mcts.md, "Time model"): the game's
           // neutral values are the paper's (full grip and brake, no entry limit).
           {"racing_line_choice", "1", "1: the racing line is a lateral choice beside the lanes (needs a racing line)"},
           {"entry_limit", "1", "1: a checkpoint's speed is at most the v* of the section after it too"},
           {"plan_grip_margin", "tracker's grip_margin, else 1", "fraction of the lateral limit the game's v* uses"},
           {"plan_brake_margin", "tracker's brake_margin, else 1", "fraction of the braking limit the game uses"},
           {"lane_change_margin_s", "0.1", "a change of lateral choice must gain more than this, s (hysteresis)"},
           {"section_time_rate", "0", "learn the ego's section times from its passages at this rate (0: off)"}}};
}

}  // namespace

const PartSpec kMctsPlannerPart = planner_spec({}, {});

MctsPlanner::MctsPlanner(ControllerContext& ctx, std::string name)
    : track_(ctx.track),
      config_(ctx.config),
      index_(ctx.kart_index),
      name_(std::move(name)),
      game_(game_params(ctx, name_)),
      planner_(search_params(ctx, name_)) {
  seed_ = static_cast<uint64_t>(ctx.params.integer("seed", static_cast<long>(ctx.config.seed())));
  if (ctx.params.integer("racing_line_choice") != 0 && ctx.params.declares("raceline"))
    line_ = racing_line_for(ctx, name_);
  period_s_ = 1.0 / ctx.config.timing().planner_hz();
  const double rate = ctx.params.number("section_time_rate");
  if (!(rate >= 0.0 && rate <= 1.0)) throw ConfigError(name_ + ": section_time_rate must be in [0, 1]");
  if (rate > 0.0) times_.emplace(ctx.track.num_checkpoints(), rate);
}

racing::EgoStart MctsPlanner::ego_start(const proto::WorldState& state) const {
  racing::EgoStart start;
  const auto& me = state.karts(index_);
  if (last_.waypoints_size() == 0 || last_.kart() != me.kart()) return start;
  const int line_choice = track_.num_lanes();
  const auto choice_of = [&](const proto::Waypoint& w) {
    return w.racing_line() && line_ ? line_choice : static_cast<int>(w.lane());
  };
  // The choice the kart drove into its last checkpoint, when it is where the plan said.
  if (const proto::Waypoint* w = plan::waypoint_at(last_.waypoints(), me.passed()))
    if (w->lane() == me.lane()) start.choice = choice_of(*w);
  // The moves to the checkpoints the kart reaches before this plan is in force.
  const double in_force = state.time() + period_s_;
  for (uint32_t step = 0;; ++step) {
    const proto::Waypoint* w = plan::waypoint_at(last_.waypoints(), me.passed() + 1 + step);
    if (w == nullptr || w->time() >= in_force) break;
    start.forced.push_back(choice_of(*w));
  }
  return start;
}

proto::Plan MctsPlanner::plan(const proto::WorldState& state) {
  const auto& me = state.karts(index_);
  if (me.finished() || me.dnf()) return proto::Plan{};
  const RacingLine* line = line_ ? &*line_ : nullptr;
  racing::EgoStart start = ego_start(state);
  if (times_) {
    times_->observe(me);
    start.correction_s = times_->correction();
  }
  const racing::RacingGame game = racing::make_game(state, track_, config_, index_, game_, line, start);
  if (game.terminal()) return proto::Plan{};
  uint64_t mix = seed_ ^ (state.tick() * 0x9e3779b97f4a7c15ULL) ^ (static_cast<uint64_t>(index_) << 56);
  const racing::TacticalPlan tp = planner_.plan(game, mcts::splitmix64(mix));
  last_ = racing::to_proto(tp, game, track_, state, name_.c_str(), line);
  if (times_) times_->planned(last_);
  return last_;
}

racing::GameParams MctsPlanner::game_params(ControllerContext& ctx, const std::string& name) {
  const Params& p = ctx.params;
  racing::GameParams g;
  g.zeta = p.number("zeta");
  g.horizon = static_cast<int>(p.integer("horizon"));
  g.band_width = p.number("band_width");
  g.band_min = p.number("band_min");
  g.band_max = p.number("band_max");
  g.collision_window_s = p.number("collision_window_s");
  g.others_checkpoints = static_cast<int>(p.integer("others_checkpoints"));
  g.others_radius_m = p.number("others_radius_m");
  g.time_scale_s = p.number("time_scale_s");
  g.wear_straight = p.number("wear_straight");
  g.wear_curve = p.number("wear_curve");
  g.lane_change_reserve = static_cast<int>(p.integer("lane_change_reserve"));
  g.max_lane_step = static_cast<int>(p.integer("max_lane_step"));
  g.entry_limit = p.integer("entry_limit") != 0;
  g.grip_margin = p.number("plan_grip_margin", p.declares("grip_margin") ? p.number("grip_margin") : 1.0);
  g.brake_margin = p.number("plan_brake_margin", p.declares("brake_margin") ? p.number("brake_margin") : 1.0);
  g.lane_change_margin_s = p.number("lane_change_margin_s");
  if (!(g.grip_margin > 0.0 && g.grip_margin <= 1.0) || !(g.brake_margin > 0.0 && g.brake_margin <= 1.0))
    throw ConfigError(name + ": plan_grip_margin and plan_brake_margin must be in (0, 1]");
  if (g.lane_change_margin_s < 0.0) throw ConfigError(name + ": lane_change_margin_s must be >= 0");
  if (g.zeta < 0.0 || g.zeta > 1.0) throw ConfigError(name + ": zeta must be in [0, 1]");
  if (g.horizon < 1 || g.horizon > 24) throw ConfigError(name + ": horizon must be in [1, 24]");
  return g;
}

racing::SearchParams MctsPlanner::search_params(ControllerContext& ctx, const std::string& name) {
  racing::SearchParams s;
  const Params& p = ctx.params;
  const bool lockstep = ctx.config.mode() == proto::MODE_LOCKSTEP;
  const double hz = ctx.config.timing().planner_hz();
  s.iterations = p.integer("iterations");
  const double time_budget = p.number("time_budget_s", std::min(0.9, 0.9 / std::max(hz, 1e-3)));
  if (lockstep) {
    s.seconds = 0.0;  // deterministic: iterations only
    if (s.iterations <= 0) throw ConfigError(name + ": lockstep needs iterations > 0");
  } else {
    s.seconds = time_budget;
    s.iterations = 0;
    if (!(s.seconds > 0.0)) throw ConfigError(name + ": time_budget_s must be > 0");
  }
  s.exploration = p.number("exploration");
  s.max_nodes = static_cast<size_t>(p.integer("max_nodes"));
  s.min_pv_visits = static_cast<uint32_t>(p.integer("min_pv_visits"));
  return s;
}

}  // namespace pitwall
