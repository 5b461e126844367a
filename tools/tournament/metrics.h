// The paper's tournament metrics: per race (from the server's Results and the
// race's replay) and aggregated per team ("controller" row).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "proto/replay.pb.h"
#include "proto/tournament.pb.h"

namespace pitwall::tournament {

// Dead zone of the target-lane distance: max(d - 1.3, 0) m (the paper's metric).
inline constexpr double kLaneDeadZone = 1.3;

// How closely one kart followed its own plans at its checkpoint passages.
struct PlanTracking {
  bool planned = false;                // the kart published at least one plan
  bool shadow = false;                 // it did not: measured against the shadow planner's (shadow.h)
  uint32_t samples = 0;                // passages matched to a waypoint of the plan in force
  uint32_t unmatched = 0;              // passages with no plan in force, or no waypoint for them
  double lane_distance_sum = 0;        // sum of max(d - dead_zone, 0)
  double velocity_difference_sum = 0;  // sum of |v - planned v|
};

// For every CHECKPOINT event of kart k at tick t: the plan in force is the
// latest plan of k with effective_tick <= t; its waypoint for the passage is
// the one whose `passed` equals k's lap-aware counter after the passage (else
// the first one for that checkpoint index); d = |event (x, y) - waypoint
// (x, y)|, v = k's speed in the state of tick t.
// `lockstep`: plans come one per planner period P = effective_tick - tick, so
// the plan in force at t is the one with effective_tick in (t - P, t]; when
// the latest recorded plan is older, the plan in force was not recorded and
// the passage counts as unmatched instead of being held against a stale plan.
std::map<uint32_t, PlanTracking> plan_tracking(const std::vector<proto::ReplayRecord>& records,
                                               double dead_zone = kLaneDeadZone, bool lockstep = false);
// From a replay file; lockstep when its header's config says so. A damaged
// replay throws DamagedFile unless `accept_damaged` (then what it holds counts).
// `shadow_iterations` > 0: every kart of the config without a plan in the
// replay is measured against the plans of the shadow planner (shadow.h) with
// that budget, made from the replay's states (tracking.shadow).
std::map<uint32_t, PlanTracking> plan_tracking_file(const std::string& replay_path, bool accept_damaged = false,
                                                    double dead_zone = kLaneDeadZone, int64_t shadow_iterations = 0);

struct TeamInfo {
  std::string name;
  std::string controller;
};

// Per-team numbers of one race: `teams` maps team id -> name/controller.
// win: strictly more team points than every other team; tie: shares the top.
std::vector<proto::TeamRaceMetrics> race_metrics(const proto::Results& results,
                                                 const std::map<uint32_t, TeamInfo>& teams,
                                                 const std::map<uint32_t, PlanTracking>& tracking);

// One row per team over the clean records (failed and flagged ones are skipped);
// sorted by wins, then points per race.
// A clean result: the race finished and no kart's agent was waited for
// until the guard (late controls) or found gone (agent lost). Only clean
// races count in the tables; the others are listed as flagged.
bool clean_result(const proto::RaceRecord& record);
// Why a finished race is flagged ("late controls 2, agents lost 1, 2 attempts"), empty when it is not
// (a race that finished cleanly on a second attempt is flagged too, and counted).
std::string flag_of(const proto::RaceRecord& record);
std::vector<proto::ControllerRow> aggregate(const std::vector<proto::RaceRecord>& records);
// Head to head over the clean records: for every two teams of a race, the
// one with more team points wins it (for two teams exactly the race's win),
// equal points are a tie. One entry per pairing, in order of first meeting.
std::vector<proto::HeadToHead> head_to_head(const std::vector<proto::RaceRecord>& records);

// The report: overall rows, one TrackReport per track (in `track_order`),
// counts of scheduled / finished / failed / missing.
proto::TournamentReport build_report(const proto::Schedule& schedule, const std::vector<proto::RaceRecord>& records);

}  // namespace pitwall::tournament
