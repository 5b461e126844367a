#include "agents/controllers/mcts_planner.h"

#include <algorithm>

namespace pitwall {

MctsPlanner::MctsPlanner(ControllerContext& ctx, std::string name)
    : track_(ctx.track),
      config_(ctx.config),
      index_(ctx.kart_index),
      name_(std::move(name)),
      planner_(search_params(ctx, name_)) {
  auto& p = ctx.params;
  game_.zeta = p.number("zeta", game_.zeta);
  game_.horizon = static_cast<int>(p.integer("horizon", game_.horizon));
  game_.band_width = p.number("band_width", game_.band_width);
  game_.band_min = p.number("band_min", game_.band_min);
  game_.band_max = p.number("band_max", game_.band_max);
  game_.collision_window_s = p.number("collision_window_s", game_.collision_window_s);
  game_.others_checkpoints = static_cast<int>(p.integer("others_checkpoints", game_.others_checkpoints));
  game_.others_radius_m = p.number("others_radius_m", game_.others_radius_m);
  game_.time_scale_s = p.number("time_scale_s", game_.time_scale_s);
  game_.wear_straight = p.number("wear_straight", game_.wear_straight);
  game_.wear_curve = p.number("wear_curve", game_.wear_curve);
  game_.lane_change_reserve = static_cast<int>(p.integer("lane_change_reserve", 1));
  game_.max_lane_step = static_cast<int>(p.integer("max_lane_step", 1));
  seed_ = static_cast<uint64_t>(p.integer("seed", static_cast<long>(ctx.config.seed())));
  if (game_.zeta < 0.0 || game_.zeta > 1.0) throw ConfigError(name_ + ": zeta must be in [0, 1]");
  if (game_.horizon < 1 || game_.horizon > 24) throw ConfigError(name_ + ": horizon must be in [1, 24]");
}

proto::Plan MctsPlanner::plan(const proto::WorldState& state) {
  const auto& me = state.karts(index_);
  if (me.finished() || me.dnf()) return proto::Plan{};
  const racing::RacingGame game = racing::make_game(state, track_, config_, index_, game_);
  if (game.terminal()) return proto::Plan{};
  uint64_t mix = seed_ ^ (state.tick() * 0x9e3779b97f4a7c15ULL) ^ (static_cast<uint64_t>(index_) << 56);
  const racing::TacticalPlan tp = planner_.plan(game, mcts::splitmix64(mix));
  return racing::to_proto(tp, game, track_, state, name_.c_str());
}

racing::SearchParams MctsPlanner::search_params(ControllerContext& ctx, const std::string& name) {
  racing::SearchParams s;
  auto& p = ctx.params;
  const bool lockstep = ctx.config.mode() == proto::MODE_LOCKSTEP;
  const double hz = ctx.config.timing().planner_hz();
  s.iterations = p.integer("iterations", 20000);
  const double time_budget = p.number("time_budget_s", std::min(0.9, 0.9 / std::max(hz, 1e-3)));
  if (lockstep) {
    s.seconds = 0.0;  // deterministic: iterations only
    if (s.iterations <= 0) throw ConfigError(name + ": lockstep needs iterations > 0");
  } else {
    s.seconds = time_budget;
    s.iterations = 0;
    if (!(s.seconds > 0.0)) throw ConfigError(name + ": time_budget_s must be > 0");
  }
  s.exploration = p.number("exploration", s.exploration);
  s.max_nodes = static_cast<size_t>(p.integer("max_nodes", static_cast<long>(s.max_nodes)));
  s.min_pv_visits = static_cast<uint32_t>(p.integer("min_pv_visits", s.min_pv_visits));
  return s;
}

}  // namespace pitwall
