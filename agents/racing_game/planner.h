// The high-level tactical planner: the racing game solved by MCTS (max^n
// UCT), its principal variation turned into waypoints (proto::Plan).
//
// The line follows the tree's most visited children (the principal
// variation); where the ego changes its lateral choice without gaining more
// than lane_change_margin_s over keeping it, the line keeping it replaces
// the rest (hysteresis, see keep_unless_better). The tree rarely reaches the horizon
// within a real-time budget, so the line is completed beyond the tree (cut
// where a move has fewer than min_pv_visits visits) by a deterministic
// continuation: each player keeps its lane at the fastest legal band (or,
// when its lane has no legal band, takes the fastest legal action, nearest
// lane first). Plans therefore always cover every player to the final
// checkpoint.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/mcts/uct.h"
#include "agents/racing_game/game.h"
#include "common/raceline.h"
#include "common/track.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall::racing {

static_assert(mcts::Game<RacingGame>);
static_assert(kMaxPlayers <= mcts::kMaxPlayers);

// Rollouts: uniform over the legal actions (by rejection, see RacingGame::random_action).
struct RacingRollout {
  mcts::Action operator()(const RacingGame& game, mcts::Rng& rng, mcts::Action* buf) const {
    return game.random_action(rng, buf);
  }
};

using RacingSearch = mcts::Search<RacingGame, RacingRollout>;

struct SearchParams {
  int64_t iterations = 20000;  // 0: wall time only
  double seconds = 0.0;        // 0: iterations only
  double exploration = 0.7;    // UCT c (returns are seconds / time_scale_s)
  size_t max_nodes = size_t{1} << 20;
  // Principal-variation moves visited fewer times than this are statistical
  // noise: the line switches to the continuation there.
  uint32_t min_pv_visits = 32;
};

// One move of the planned line.
struct PlannedMove {
  int player = 0;
  int32_t action = 0;
  PlayerState after;       // the player's state at the checkpoint it moved to
  bool from_tree = false;  // on the principal variation (else continuation)
};

struct TacticalPlan {
  mcts::Result search;
  std::vector<PlannedMove> line;     // play order, to the terminal state
  std::vector<double> final_scores;  // paper's objective of each player at the end of the line (s)
};

// The continuation's choice for the player to move (see above).
int32_t continuation_action(const RacingGame& game);

class TacticalPlanner {
 public:
  explicit TacticalPlanner(const SearchParams& params);
  // Searches from `root` with the given seed; deterministic for an iteration budget.
  TacticalPlan plan(const RacingGame& root, uint64_t seed);
  const SearchParams& params() const { return params_; }

 private:
  // Hysteresis on the line: at each ego move that changes its lateral
  // choice, the line that keeps the choice there (its fastest band, then the
  // continuation) replaces it unless the change gains more than the
  // objective's lane_change_margin_s charge. `end` is the line's end state.
  static void keep_unless_better(const RacingGame& root, std::vector<PlannedMove>& line, RacingGame& end);

  SearchParams params_;
  RacingSearch search_;
};

// The line as a proto::Plan: the ego's (player 0's) waypoints and the
// others' predicted moves (KartPlan per player, kart = its id). Positions are
// track.point(checkpoint s, target offset); times are race times. A move on
// the racing line (Model::racing_line) gets racing_line = true, the line's
// offset at its checkpoint and the referee's lane of that offset.
proto::Plan to_proto(const TacticalPlan& plan, const RacingGame& root, const Track& track,
                     const proto::WorldState& state, const char* planner_name, const RacingLine* line = nullptr);

}  // namespace pitwall::racing
