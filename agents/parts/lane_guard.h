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
// With `lane_guard_settle` the guard also acts on the change that uses up
// the limit (the kart at a count of L - step meaning to reach a lane `step`
// away): it holds the far edge of that lane, so the kart arrives in it
// settled rather than still crossing. Without it, a kart that reached the
// limit crossing at 6 m/s 1.7 m from its lane's edge at 15 m/s could not
// turn back in time (hairpin-490-limit-1: docs/training.md, "Tracks drawn
// by hand"). On by default since the committed tournaments were raced again
// with it (docs/journal/2026-12-24-lane-guard-settle-by-default.md).
//
// With `lane_guard_commit` a kart one change short of the limit that is out
// of its lane (in the next lane over, or beyond it) and is not meaning to
// change (no intended lane, or its own) is held in that next lane, unless it
// will be back in its own lane by the next passage with `lane_guard` to
// spare (the offset moving at its rate until then). Without it, such a kart
// coming back passed the checkpoint a few centimetres on the far side of the
// edge at 2 m/s sideways: counted in the lane it was leaving, at the limit,
// and in its own lane again at the next checkpoint, an illegal change (six
// of the seven of the hand-made tournament of 2026-12-24, five of them
// e2e's, which has no intended lane).
//
// The rule is here, once; what a tracker does about it (steer back towards
// the centre of the lane held, pure pursuit `lane_guard_lookahead` metres
// ahead) is the wearer's (agents/controllers/lane_guard.h).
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
  // Reads lane_guard, lane_guard_time, lane_guard_lookahead,
  // lane_guard_settle and lane_guard_commit; L is the race's (common/rules.h).
  LaneGuard(const Track& track, const proto::RaceConfig& config, const Params& params);

  // The lane the kart means to be in at its next passage: the plan's next
  // waypoint (plan in force), else the racing line's lane at the next
  // checkpoint (`line` given), else unknown.
  std::optional<int> intended_lane(const proto::KartState& me, const proto::Plan* plan, const RacingLine* line) const;

  // What the guard holds now: the side the kart must not move towards, +1
  // (larger offsets), -1 (smaller offsets) or 0 (free), and the lane whose
  // edge that is (the kart's own, with lane_guard_settle the lane it is
  // changing to, with lane_guard_commit the one it is out in): see the
  // header comment.
  struct Hold {
    int side = 0;
    int lane = -1;
  };
  Hold hold(const proto::KartState& me, std::optional<int> intended) const;
  int held_side(const proto::KartState& me, std::optional<int> intended) const { return hold(me, intended).side; }

  // Where the offset will be at the next passage, its rate held, m.
  double offset_at_passage(const proto::KartState& me) const;

  // Pure pursuit distance of the steer back to the lane centre, m.
  double lookahead() const { return lookahead_; }

 private:
  bool guarded(const proto::KartState& me, std::optional<int> intended) const;
  // lane_guard_settle: the intended change to another lane uses up the limit.
  bool settling(const proto::KartState& me, std::optional<int> intended) const;
  // lane_guard_commit: the lane next to its own that a kart at L - 1 out of
  // its lane (and not meaning another) is held in, unless by the passage it
  // is back with lane_guard to spare.
  std::optional<int> committed_lane(const proto::KartState& me, std::optional<int> intended) const;
  // +1 / -1 when the kart is within reach of the edge between `lane` and
  // `neighbour` on the neighbour's side, else 0.
  int near_edge(const proto::KartState& me, int lane, int neighbour) const;
  // How fast the kart's offset grows, m/s (its velocity across the centre line).
  double offset_rate(const proto::KartState& me) const;

  const Track& track_;
  int limit_;
  double margin_;
  double time_;
  double lookahead_;
  bool settle_;
  bool commit_;
};

}  // namespace pitwall
