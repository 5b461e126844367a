// The tactical planner part shared by the hierarchical controllers
// (mcts-pursuit, mcts-lqng, mcts-rl, mcts-stanley): the paper's discrete
// racing game around the ego (racing::make_game), searched by max^n MCTS
// (racing::TacticalPlanner), out as waypoints (racing::to_proto). Its
// parameters and their defaults: kMctsPlannerPart (the game's and the
// search's own defaults, racing::GameParams and racing::SearchParams, except
// where the table says the planner departs from them).
#pragma once

#include <optional>
#include <string>

#include "agents/controller.h"
#include "agents/racing_game/from_state.h"
#include "agents/racing_game/planner.h"
#include "agents/racing_game/section_times.h"

namespace pitwall {

extern const PartSpec kMctsPlannerPart;

class MctsPlanner : public Planner {
 public:
  // `name` is the controller's, for errors and the plan's planner field.
  MctsPlanner(ControllerContext& ctx, std::string name);
  proto::Plan plan(const proto::WorldState& state) override;

 private:
  // What the plan in force (the previous one) commits the ego to before the
  // new plan takes over, one planner period after `state`.
  racing::EgoStart ego_start(const proto::WorldState& state) const;
  static racing::SearchParams search_params(ControllerContext& ctx, const std::string& name);
  static racing::GameParams game_params(ControllerContext& ctx, const std::string& name);

  const Track& track_;
  proto::RaceConfig config_;
  int index_;
  std::string name_;
  racing::GameParams game_;
  std::optional<RacingLine> line_;  // the racing line as a lateral choice (when the controller has one)
  double period_s_ = 0.5;           // planner period: a plan is in force this long after its state
  proto::Plan last_;                // the previous plan (in force until this one takes over)
  uint64_t seed_ = 1;
  racing::TacticalPlanner planner_;
  // Learned section times (section_time_rate > 0; racing_game/section_times.h).
  std::optional<racing::SectionTimes> times_;
};

}  // namespace pitwall
