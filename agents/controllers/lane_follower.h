// The lane follower as a plain Tracker, for code that drives karts without an
// agent process (the training environment's scripted traffic,
// tools/train/racing_env.h). Its parameters are the controller's
// (lane_follower.cpp): lane, grip_margin, brake_margin, lookahead_base,
// lookahead_gain, speed_gain, max_speed, follow_gap.
#pragma once

#include <memory>

#include "agents/controller.h"

namespace pitwall {

std::unique_ptr<Tracker> make_lane_follower(ControllerContext& ctx);

}  // namespace pitwall
