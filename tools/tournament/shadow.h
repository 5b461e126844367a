// The shadow planner: for karts whose agents publish no plans (e2e,
// fixed-rl, fixed-lqng), the plans the hierarchical teams' tactical planner
// (MctsPlanner, agents/controllers/mcts_planner.h: the same game and search
// with the same defaults and the race seed) would have made from the race's
// recorded states, on the lockstep schedule of the race's planner rate
// (agents/control_loop.h), so that lane distance and speed difference can be
// computed for every team, as the paper does. Deterministic: the budget is
// an iteration count whatever the race's mode.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall::tournament {

// The default budget of a shadow plan (docs/tournaments.md: what it costs).
inline constexpr int64_t kShadowIterations = 1000;

// Rebuilds what the recorder leaves out of a state, from the states before
// it: each kart's checkpoint_times (last passage time per checkpoint, -1
// when none; the start checkpoint 0), from the CHECKPOINT events. Feed every
// recorded state in tick order.
class CheckpointTimes {
 public:
  explicit CheckpointTimes(int checkpoints) : checkpoints_(checkpoints) {}
  void restore(proto::WorldState& state);

 private:
  int checkpoints_;
  std::map<uint32_t, std::vector<double>> times_;  // kart id -> per checkpoint
};

// Whether the planner of a race with this config plans from the state of `tick`.
bool shadow_request(const proto::RaceConfig& config, uint64_t tick);

// The shadow plans of the karts `karts` (ids) from `states`: the recorded
// states at the request ticks (shadow_request), in tick order, checkpoint
// times restored. Each plan has tick = its state's, effective_tick = tick +
// the planner period, kart = its kart, planner "shadow".
std::vector<proto::Plan> shadow_plans(const proto::RaceConfig& config, const Track& track,
                                      const std::vector<proto::WorldState>& states, const std::set<uint32_t>& karts,
                                      int64_t iterations = kShadowIterations);

}  // namespace pitwall::tournament
