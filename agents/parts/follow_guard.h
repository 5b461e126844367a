// The follow guard, a reflex any tracker can wear (agents/controllers/
// follow_guard.h wears it): the follower is responsible for a collision
// (eq. gen_coll_avoid; the referee charges a kart behind another whose body
// gap is under the rules' s1), so a kart closing on one ahead of it holds its
// throttle before the gap is gone. For every other kart still racing ahead
// of it by at most `follow_guard_range` along the track and overlapping it
// sideways (offsets closer than the kart's width plus `follow_guard_side`),
// the body gap (along the track, less the kart length) must stay above the
// rules' required gap (common/rules.h `required_gap`: s1 for a kart behind) +
// `follow_guard_margin` + the closing speed times `follow_guard_time` + the
// distance that brakes the closing speed away at max_brake. Under it
// the throttle is capped: at 0 while the gap is not closing, at
// -`follow_guard_brake` while it is.
//
// Why: the policies close up to the kart ahead. mcts-rl's, trained on plans
// that take the racing line, did so wherever its plan put it (3.5 charges a
// kart a race in the tournament without the guard), and a game whose plans
// keep their distance did not change that
// (docs/journal/2026-12-25-mcts-rl-trained-on-the-line.md); fixed-rl and e2e
// won races by pushing too (docs/journal/2026-12-25-the-follow-guard-raced.md).
#pragma once

#include <optional>

#include "agents/parts/params.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

extern const PartSpec kFollowGuardPart;

class FollowGuard {
 public:
  // Reads follow_guard_time, follow_guard_margin, follow_guard_range,
  // follow_guard_side and follow_guard_brake; the rules (s0, s1,
  // behind_margin), the kart's length and width and max_brake are the race's.
  FollowGuard(const Track& track, const proto::RaceConfig& config, const Params& params);

  // The least body gap a kart must keep to one `ahead` metres ahead of it
  // along the track and closing at `closing` m/s (negative: opening): the
  // rules' required gap (common/rules.h: s1 behind, s0 side by side) and the
  // guard's margins.
  double required_gap(double ahead, double closing) const;
  // The throttle cap for the kart at `index`, or none when no kart ahead is
  // too close.
  std::optional<double> throttle_cap(const proto::WorldState& state, int index) const;

 private:
  const Track& track_;
  proto::Rules rules_;
  double length_, width_, max_brake_;
  double time_, margin_, range_, side_, brake_;
};

}  // namespace pitwall
