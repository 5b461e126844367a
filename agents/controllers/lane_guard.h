// The lane guard (agents/parts/lane_guard.h) worn by a tracker: where the
// guard holds a side, a steer of the tracker's command towards that side is
// clamped to the pure-pursuit steer back to the lane centre
// (lane_guard_lookahead ahead), so the kart stays in its lane (or returns to
// it) when another change would use up or break the limit. Worn by mcts-lqng,
// fixed-lqng, mcts-rl, fixed-rl and e2e.
#pragma once

#include <memory>
#include <optional>

#include "agents/controller.h"
#include "common/raceline.h"

namespace pitwall {

// `inner` wearing the guard; the kart's intended lane comes from the plan in
// force, else from `line` (without one, a count at L or more guards, and at
// L - 1 a kart out of its lane: lane_guard_commit).
// `inner` itself when lane_guard is 0.
std::unique_ptr<Tracker> wear_lane_guard(ControllerContext& ctx, std::unique_ptr<Tracker> inner,
                                         std::optional<RacingLine> line = std::nullopt);

}  // namespace pitwall
