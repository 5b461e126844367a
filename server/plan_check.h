// Which plans the server takes into the replay and the tournament tables: a
// plan names its kart's coming passages (proto/plan.proto), so its size is
// bounded by the race (its horizon) and its numbers by the track. The
// owner check (the writer owns the kart) is the caller's (ControlDesk::owns).
// No DDS.
#pragma once

#include <cstdint>

#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/plan.pb.h"

namespace pitwall::sim {

enum class PlanProblem {
  None,
  TooLong,        // more than kMaxPlanWaypoints waypoints in one list (Rejections.plan_too_long)
  BeyondHorizon,  // a waypoint past the race's horizon (Rejections.plan_beyond_horizon)
  // a non-finite number, or a checkpoint, lane or kart out of range (Rejections.plan_invalid); the last
  // value (describe names 0..Invalid)
  Invalid,
};

const char* describe(PlanProblem p);

// At most this many waypoints in one list (the ego's, or one other kart's).
constexpr int kMaxPlanWaypoints = 1024;

// The race's horizon for plans: every waypoint's passage counter at most
// (laps + 1) x checkpoints (the race's passages, and one lap more: a
// planner predicts a kart ahead of its own up to a lap past the finish),
// and a list no longer than that many waypoints.
uint64_t plan_horizon(const proto::RaceConfig& config, const Track& track);

// `p` already parsed, its kart a kart of the race.
PlanProblem check_plan(const proto::Plan& p, const proto::RaceConfig& config, const Track& track);

}  // namespace pitwall::sim
