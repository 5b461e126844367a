// The parts controllers take their references from: the racing line (param
// `raceline`: a .raceline file, else the file beside the config's track,
// tracks/<name>.raceline, else one optimised at start-up, about 30 ms) and
// the target sources of the policy trackers (agents/parts/targets.h).
#pragma once

#include <string>

#include "agents/controller.h"
#include "agents/parts/targets.h"
#include "common/raceline.h"

namespace pitwall {

extern const PartSpec kRacingLinePart;
// Throws ConfigError (prefixed with `who`) when the file is unreadable or for another track.
RacingLine racing_line_for(ControllerContext& ctx, const std::string& who);

extern const PartSpec kTargetsPart;
// The target source of `kind` on `line` (kept by reference; plan and racing
// line), made drivable at the kart's min_lane_radius (default: 12 m for plan
// targets, off otherwise; checkpoints never).
TargetSource make_targets(ControllerContext& ctx, TargetKind kind, const RacingLine& line);

}  // namespace pitwall
