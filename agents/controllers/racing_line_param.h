// The racing line a controller follows: param `raceline` (a .raceline file),
// else the file beside the config's track (tracks/<name>.raceline), else one
// optimised at start-up (common/raceline.h, about 30 ms).
#pragma once

#include <string>

#include "agents/controller.h"
#include "common/raceline.h"

namespace pitwall {

// Throws ConfigError (prefixed with `who`) when the file is unreadable or for another track.
RacingLine racing_line_for(ControllerContext& ctx, const std::string& who);

}  // namespace pitwall
