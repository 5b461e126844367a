// The one plan reader: which waypoint of a plan (proto::Plan) applies to a
// kart. A plan holds, for the planning kart (Plan.waypoints) and for each kart
// it predicts (Plan.others), one waypoint per coming checkpoint passage, in
// order, numbered by the kart's own lap-aware passage counter
// (KartState.passed): the waypoint with passed = p is where the kart should be
// as it makes its p-th passage. Trackers, the policy's targets and the
// tournament's plan-tracking metric all read plans through these functions.
#pragma once

#include <cstdint>

#include "common/track.h"
#include "proto/plan.pb.h"

namespace pitwall::plan {

using Waypoints = google::protobuf::RepeatedPtrField<proto::Waypoint>;

// The waypoint for the kart's `passed`-th passage, or null when the plan has none.
const proto::Waypoint* waypoint_at(const Waypoints& waypoints, uint32_t passed);

// The kart's next waypoint: the one for its next passage (passed + 1), or null.
inline const proto::Waypoint* next_waypoint(const Waypoints& waypoints, uint32_t passed) {
  return waypoint_at(waypoints, passed + 1);
}

// The waypoints `plan` holds for kart id `kart` (its own when it is the
// planning kart, else its predicted moves), or null when it predicts none.
const Waypoints* waypoints_of(const proto::Plan& plan, uint32_t kart);

// The lateral offset of lane `lane` (a number from a state or a waypoint):
// the nearest lane of `track` for an index out of range, never a throw.
double lane_offset(const Track& track, uint32_t lane);

// The lateral offset a waypoint asks for at its checkpoint: the racing line's
// offset there (Waypoint.racing_line, kept within the track), else its lane's
// centre (lane_offset).
double target_offset(const proto::Waypoint& w, const Track& track);

}  // namespace pitwall::plan
