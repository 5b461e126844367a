// The ways of writing a track (proto/track.proto, docs/tracks.md) turned into
// the one form the track model builds from: plain straights and arcs.
//
// - Solved straights: one or two straights say `solve: true` instead of a
//   length. The corners' angles must sum to +-360 degrees (else the heading
//   cannot close: refused, with the sum). With the solved straights at length
//   0 the chain ends `g` short of its start; one straight of direction d gets
//   the length g . d (refused when g has more than closure_tolerance across d:
//   a second straight is needed), two get the solution of L1 d1 + L2 d2 = g
//   (refused when they are nearly parallel or a length comes out below 0.01 m).
// - Centre points: the corners P_0 .. P_{n-1} of a closed polygon in the
//   direction of travel. Corner k (turn theta_k between the edges into and out
//   of P_k) becomes an arc of its radius r_k, tangent to both edges, which it
//   touches t_k = r_k tan(|theta_k| / 2) from P_k; the rest of each edge is a
//   straight. The track starts where the straight out of P_0 starts.
#pragma once

#include <vector>

#include "proto/track.pb.h"

namespace pitwall {

// The spec with every authoring form resolved: only plain segments (the
// solved lengths filled in, the polygon replaced by its segments and start
// pose), everything else as given. A spec already plain comes back unchanged.
// Expects validated header fields; throws TrackError naming the field.
proto::Track close_track(const proto::Track& spec);

// Per segment of a closed spec: whether its checkpoints count as straight for
// the lane-change rule. Straights do; an arc does when its lane_rule says so,
// or, on LANE_RULE_AUTO, when its bend (the run of consecutive arcs turning
// the same way, across the start line too) turns less than straight_bend_deg
// (a gentle arc), unless it lies in a stretch of bend_window metres that holds
// only gentle arcs and turns straight_bend_deg its way, net (a curve drawn as
// many points of a polygon). A straight shorter than bend_window between two
// curves turning the same way, one of them in such a stretch, is curve too.
std::vector<bool> straight_for_lanes(const proto::Track& closed);

// Centre-line length of an arc, and of a straight or an arc, metres.
double arc_length(const proto::Arc& arc);
double segment_length(const proto::Segment& segment);

}  // namespace pitwall
