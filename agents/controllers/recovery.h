// The recovery reflex, a part any tracker can wear: a kart slower than
// 0.5 m/s for stuck_s of race time - wedged against a wall or a kart -
//   1. backs out: reverses for recover_s (at most 3 m/s) with the steer that
//      turns its nose back towards the track's direction; with step 2 on, a
//      kart facing backwards (more than 90 degrees off) skips this: the way
//      out is ahead - unless the last recovery turned round from within 1 m
//      of here (its nose is at a wall): then it backs out first;
//   2. rejoins for rejoin_s (0: skip): turns round at full lock at 3 m/s while
//      it faces backwards, then the lane follower (lane_follower.h) on the
//      lane nearest the centre line, capped at rejoin_speed, drives (a policy
//      otherwise drove straight back into the wall it had backed away from,
//      docs/training.md);
// then hands back to the tracker it wears (Tracker::interrupted() tells it
// first). stuck_s 0 turns it off. Each recovery is a warning in the agent log.
#pragma once

#include <memory>
#include <string>

#include "agents/controller.h"

namespace pitwall {

extern const PartSpec kRecoveryPart;

// `inner` wearing the reflex (or `inner` itself when stuck_s is 0).
std::unique_ptr<Tracker> wear_recovery(ControllerContext& ctx, std::unique_ptr<Tracker> inner);

}  // namespace pitwall
