// The follow guard (agents/parts/follow_guard.h) worn by a tracker: where the
// guard caps the throttle, the tracker's command is held to the cap. Worn by
// the policy trackers (mcts-rl, fixed-rl, e2e).
#pragma once

#include <memory>

#include "agents/controller.h"

namespace pitwall {

// `inner` wearing the guard; `inner` itself when follow_guard_time is 0.
std::unique_ptr<Tracker> wear_follow_guard(ControllerContext& ctx, std::unique_ptr<Tracker> inner);

}  // namespace pitwall
