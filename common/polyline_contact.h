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

}  // namespace pitwall
