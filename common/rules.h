// The paper's rule functions on top of the track model, each written once and
// used by the referee, the planner, the observation and the training env: the
// "behind" relation and the at-fault decision of eq. (gen_coll_avoid), the
// recent-lane-change counter l (eq. gen_lane_var), the lane-change limit L
// and its test (eq. gen_lane_lim).
#pragma once

#include <vector>

#include "common/track.h"
#include "proto/config.pb.h"

namespace pitwall {

// Lap-aware progress along the race: laps * length + s, where a kart that
// starts ahead of the line starts with its s and lap 0.
inline double race_progress(const Track& track, int lap, double s) { return lap * track.length() + s; }

// i is behind j when j's race progress exceeds i's by more than `margin`
// metres. Behind karts must keep the larger gap s1, others s0.
bool behind(double progress_i, double progress_j, double margin);

// Required gap of kart i to kart j under eq. (gen_coll_avoid).
double required_gap(double progress_i, double progress_j, double margin, double s0, double s1);

// Who is at fault when karts a and b are `gap` metres apart and b leads a by
// `ds` metres along the track (eq. gen_coll_avoid, the follower responsible):
// a kart behind the other is at fault when the gap is below its required gap
// s1 (the one ahead never); karts side by side (neither behind) are both at
// fault below s0.
struct Fault {
  bool a = false;
  bool b = false;
};
Fault at_fault(double ds, double gap, const proto::Rules& rules);

// Recent-lane-change counter l (eq. gen_lane_var) at a checkpoint passage:
// +1 when the section type is unchanged and the lane changed, unchanged when
// the lane is the same, and 0 when the section type changes. (The equation's
// literal "0 otherwise" would also reset on a kept lane; the text and the
// authors' implementation count changes over the whole contiguous section.)
int next_lane_changes(int l_prev, bool straight_prev, bool straight_now, int lane_prev, int lane_now);

// L in force for a race: rules.lane_change_limit when the config sets it,
// else the track's.
int lane_change_limit(const Track& track, const proto::RaceConfig& config);

// The lane-change limit (eq. gen_lane_lim) holds at a state: curves are free.
inline bool lane_changes_legal(int l, bool on_straight, int limit) { return !on_straight || l <= limit; }

// A passage that moved the counter from l_prev to l is an illegal lane change:
// on a straight, beyond L, and the count grew (each change beyond L counts
// once; a count already beyond L that stays is not charged again).
inline bool illegal_lane_change(int l_prev, int l, bool on_straight, int limit) {
  return !lane_changes_legal(l, on_straight, limit) && l > l_prev;
}

// The illegal lane changes a lap of a kart that passes every checkpoint k at
// lateral offset offsets[k] (a racing line, say), counted as the referee
// counts them, the count carried on from the lap before. A racing line with
// more changes on a straight than L makes every kart that follows it break
// the rule (a track with L = 0, for one).
int illegal_changes_per_lap(const Track& track, const std::vector<double>& offsets, int limit);

}  // namespace pitwall
