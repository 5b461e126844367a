// The high-level tactical planner: the racing game solved by MCTS (max^n
// UCT), its principal variation turned into waypoints (proto::Plan).
//
// The tree rarely reaches the horizon within a real-time budget, so the line
// is completed beyond the principal variation (cut where a move has fewer
// than min_pv_visits visits) by a deterministic
// continuation: each player keeps its lane at the fastest legal band (or,
// when its lane has no legal band, takes the fastest legal action, nearest
// lane first). Plans therefore always cover every player to the final
// checkpoint.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/mcts/uct.h"
#include "agents/racing_game/game.h"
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
  SearchParams params_;
  RacingSearch search_;
};

// The line as a proto::Plan: the ego's (player 0's) waypoints and the
// others' predicted moves (KartPlan per player, kart = its id). Positions are
// track.point(checkpoint s, lane offset); times are race times.
proto::Plan to_proto(const TacticalPlan& plan, const RacingGame& root, const Track& track,
                     const proto::WorldState& state, const char* planner_name);

}  // namespace pitwall::racing
