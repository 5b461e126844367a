// Contacts between closed polylines (the track's walls): every pair of
// segments that cross or touch, found with a uniform grid instead of testing
// every pair, with exact orientation tests (a crossing through a vertex counts).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

namespace pitwall {

// Whether the closed segments [a, b] and [c, d] share at least one point.
bool segments_touch(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const Eigen::Vector2d& d);

// Segment `index` of polyline `line`: from point index to point index + 1
// (the last one closes the polyline back to point 0).
struct SegmentRef {
  size_t line = 0;
  size_t index = 0;
};

struct Contact {
  SegmentRef a, b;
};

// The first contact, in a deterministic order, between two segments of the
// closed polylines `lines` that are not neighbours on one polyline (those
// share a vertex by construction). O(n log n) in the number of segments when
// no grid cell holds many of them (segments about as long as the grid cells,
// spread over the plane: a track's walls).
std::optional<Contact> first_contact(const std::vector<std::vector<Eigen::Vector2d>>& lines);

// Two points of one closed polyline closer than a radius that lie on
// different passes of the line through the circle of that radius around the
// first: the line leaves the circle between them, both ways round.
struct ClosePair {
  size_t i = 0, j = 0;  // point indices, i < j
  double distance = 0.0;
};

// The closest such pair of `points` (a closed line sampled about evenly),
// nullopt when there is none. Points are binned in a uniform grid of cell
// side `radius`; each point's own pass is walked both ways from it.
std::optional<ClosePair> closest_other_pass(const std::vector<Eigen::Vector2d>& points, double radius);

}  // namespace pitwall
