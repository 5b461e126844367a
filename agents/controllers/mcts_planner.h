// The tactical planner shared by the hierarchical controllers (mcts-pursuit,
// mcts-lqng): the paper's discrete racing game around the ego
// (racing::make_game), searched by max^n MCTS (racing::TacticalPlanner), out
// as waypoints (racing::to_proto). Its parameters, read from the kart's
// params (defaults in brackets):
//   iterations (20000; the budget in lockstep), time_budget_s (0.9 /
//   planner_hz, at most 0.9; the budget in real time), seed (the race seed,
//   mixed with the tick and the kart), zeta (0.75), horizon (8), band_width
//   (1 m/s), band_min (6), band_max (15), collision_window_s (0.1),
//   others_checkpoints (1), others_radius_m (0: off), exploration (0.7),
//   time_scale_s (1), max_nodes (1048576), min_pv_visits (32), wear_straight
//   (1e-5 per m), wear_curve (1e-5 per m per m/s^2), lane_change_reserve (1:
//   plans use at most L - 1 changes per straight), max_lane_step (1: one lane
//   sideways per section).
#pragma once

#include <string>

#include "agents/controller.h"
#include "agents/racing_game/planner.h"

namespace pitwall {

class MctsPlanner : public Planner {
 public:
  // `name` is the controller's, for errors and the plan's planner field.
  MctsPlanner(ControllerContext& ctx, std::string name);
  proto::Plan plan(const proto::WorldState& state) override;

 private:
  static racing::SearchParams search_params(ControllerContext& ctx, const std::string& name);

  const Track& track_;
  proto::RaceConfig config_;
  int index_;
  std::string name_;
  racing::GameParams game_;
  uint64_t seed_ = 1;
  racing::TacticalPlanner planner_;
};

}  // namespace pitwall
