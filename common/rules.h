// The paper's rule functions on top of the track model: the "behind"
// relation, the recent-lane-change counter l and the lane-change limit.
#pragma once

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

}  // namespace pitwall
