// The plan gate, worn by a tracker: the plan in force is handed on only
// while a kart of another team is ahead, more than a kart length and at most
// `plan_gap` metres along the track: a pass to attempt; and (`plan_curves`
// 0, the default) only while the kart's section and the next are straights.
// Otherwise (alone, alongside, leading, in or into a curve) the tracker
// drives as without a plan: its racing line.
//
// Why: the planner's lanes are tactics, and its discrete model of the lap is
// no faster than the racing line it approximates. mcts-lqng driving every
// plan lost the complex track 0-12 to fixed-lqng in 12-race probes, 2.5 s
// behind over 3 laps; with the plan only alongside or within 8 m either way,
// 2-10; with the gate, 6-6 (the grid decides, as between twins), while the
// oval stays 10-2. Behind a rival in a curve the plan's lanes (the rival
// holds the line) cost more than the pass gains: with the pass through
// curves mcts-lqng lost 1-5 on chicane-9 and gen-9003, on straights only it
// won 5-1 on both (docs/mcts.md, "The plan gate").
#pragma once

#include <memory>

#include "agents/controller.h"
#include "agents/parts/params.h"

namespace pitwall {

extern const PartSpec kPlanGatePart;

// Whether a kart of another team than the kart at `index` is ahead of it
// along the track by more than `min_gap` and at most `max_gap` metres.
bool rival_ahead(const Track& track, const proto::WorldState& state, int index, double min_gap, double max_gap);

// Whether the section the kart at arc length `s` is in and the next one are
// straights for the lane-change rule.
bool on_straights(const Track& track, double s);

// `inner` wearing the gate; `inner` itself when plan_gap is 0.
std::unique_ptr<Tracker> wear_plan_gate(ControllerContext& ctx, std::unique_ptr<Tracker> inner);

}  // namespace pitwall
