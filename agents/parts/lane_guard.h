// The lane guard, a reflex any tracker can wear (agents/controllers/
// lane_guard.h wears it): on a straight before a straight, where the next
// lane change at a checkpoint passage would use up or break the lane-change
// limit L (the referee's count at L or more; at L - 1 while the kart means
// to keep its lane at the next passage; or where the lane it means to reach
// is more lanes away than the changes left: the referee counts each lane
// crossed at a passage, and a plan made from a stale state can ask for two
// lanes in one section), the kart must not move across the
// edge of its lane (the lane of its last passage, KartState.lane) within
// `lane_guard` metres of that edge, plus the distance it covers towards the
// edge in `lane_guard_time` seconds: at 15 m/s a kart crossing at 20 degrees
// closes 5 m/s, and 0.6 m alone left too little room to turn back (gen-9002:
// guarded from 1.75 m, the edge at 2.35 m, it reached 2.70 m). In a pack the LQ game's separation term
// and a learned policy's weaving crossed lane edges the plan kept: illegal
// changes no planner proposed (docs/mcts.md, "In traffic").
//
// The rule is here, once; what a tracker does about it (steer back towards
// the lane centre, pure pursuit `lane_guard_lookahead` metres ahead) is the
// wearer's (agents/controllers/lane_guard.h).
#pragma once

#include <optional>

#include "agents/parts/params.h"
#include "common/raceline.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

extern const PartSpec kLaneGuardPart;

class LaneGuard {
 public:
  // Reads lane_guard, lane_guard_time and lane_guard_lookahead; L is the
  // race's (common/rules.h).
  LaneGuard(const Track& track, const proto::RaceConfig& config, const Params& params);

  // The lane the kart means to be in at its next passage: the plan's next
  // waypoint (plan in force), else the racing line's lane at the next
  // checkpoint (`line` given), else unknown.
  std::optional<int> intended_lane(const proto::KartState& me, const proto::Plan* plan, const RacingLine* line) const;

  // The side the kart must not move towards now: +1 (larger offsets), -1
  // (smaller offsets) or 0 (free): see the header comment.
  int held_side(const proto::KartState& me, std::optional<int> intended) const;

  // Pure pursuit distance of the steer back to the lane centre, m.
  double lookahead() const { return lookahead_; }

 private:
  bool guarded(const proto::KartState& me, std::optional<int> intended) const;
  // How fast the kart's offset grows, m/s (its velocity across the centre line).
  double offset_rate(const proto::KartState& me) const;

  const Track& track_;
  int limit_;
  double margin_;
  double time_;
  double lookahead_;
};

}  // namespace pitwall
