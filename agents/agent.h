// The agent process: joins the race over DDS, runs its controller's control
// loop on every state message and publishes controls and plans.
#pragma once

#include <cstdint>

#include "common/track.h"
#include "proto/config.pb.h"

namespace pitwall {

struct AgentOptions {
  uint32_t kart_id = 0;
  double server_timeout_s = 10.0;  // no state for this long after the start: the server is gone
};

// Runs one agent to the end of the race. Returns the process exit code:
// 0 race finished, 1 error, 3 server never seen or lost.
int run_agent(const proto::RaceConfig& config, const Track& track, const AgentOptions& options);

}  // namespace pitwall
