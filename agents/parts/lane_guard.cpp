#include "agents/parts/lane_guard.h"

#include <algorithm>
#include <cmath>

#include "agents/parts/plan_reader.h"
#include "common/config.h"
#include "common/rules.h"

namespace pitwall {

const PartSpec kLaneGuardPart{
    "reflex",
    "lane-guard",
    "at the lane-change limit on a straight: no move across the lane's edge",
    {{"lane_guard", "0.6", "guard within this distance of the lane's edge, m (0: off)"},
     {"lane_guard_time", "0.4", "and within the distance covered towards the edge in this time, s"},
     {"lane_guard_lookahead", "8", "steer back to the lane centre at this distance ahead, m"},
     {"lane_guard_settle", "1",
      "1: also hold the far edge of the lane a change that uses up the limit goes to (0: off)"},
     {"lane_guard_commit", "1",
      "1: at L - 1, out of its lane and not back by the passage with lane_guard to spare, held where it is"}}};

LaneGuard::LaneGuard(const Track& track, const proto::RaceConfig& config, const Params& params)
    : track_(track),
      limit_(lane_change_limit(track, config)),
      margin_(params.number("lane_guard")),
      time_(params.number("lane_guard_time")),
      lookahead_(params.number("lane_guard_lookahead")),
      settle_(params.number("lane_guard_settle") != 0.0),
      commit_(params.number("lane_guard_commit") != 0.0) {
  if (!(lookahead_ > 0.0)) throw ConfigError(params.owner() + ": lane_guard_lookahead must be positive");
  if (!(time_ >= 0.0)) throw ConfigError(params.owner() + ": lane_guard_time must be 0 or more");
}

double LaneGuard::offset_rate(const proto::KartState& me) const {
  const double off_course = me.heading() - track_.heading(me.s());
  return me.speed() * std::sin(off_course) + me.lateral_speed() * std::cos(off_course);
}

std::optional<int> LaneGuard::intended_lane(const proto::KartState& me, const proto::Plan* plan,
                                            const RacingLine* line) const {
  if (plan != nullptr) {
    if (const proto::Waypoint* wp = plan::next_waypoint(plan->waypoints(), me.passed()))
      return track_.lane_at(plan::target_offset(*wp, track_));
  }
  if (line != nullptr && line->size() > 0)
    return track_.lane_at(line->offset_at(track_.checkpoint(static_cast<int>(me.checkpoint()) + 1).s));
  return std::nullopt;
}

// Both rules apply on a straight before a straight only.
bool LaneGuard::guarded(const proto::KartState& me, std::optional<int> intended) const {
  const int count = static_cast<int>(me.lane_changes());
  if (count >= limit_) return true;
  if (!intended) return false;
  const int step = std::abs(*intended - static_cast<int>(me.lane()));
  return step == 0 ? count == limit_ - 1 : count + step > limit_;
}

bool LaneGuard::settling(const proto::KartState& me, std::optional<int> intended) const {
  if (!settle_ || !intended || *intended < 0 || *intended >= track_.num_lanes()) return false;
  const int step = std::abs(*intended - static_cast<int>(me.lane()));
  return step > 0 && static_cast<int>(me.lane_changes()) + step == limit_;
}

double LaneGuard::offset_at_passage(const proto::KartState& me) const {
  const double ahead = track_.forward_distance(me.s(), track_.checkpoint(static_cast<int>(me.checkpoint()) + 1).s);
  return me.offset() + offset_rate(me) * ahead / std::max(me.speed(), 1.0);
}

std::optional<int> LaneGuard::committed_lane(const proto::KartState& me, std::optional<int> intended) const {
  const int z = static_cast<int>(me.lane());
  if (!commit_ || static_cast<int>(me.lane_changes()) != limit_ - 1 || (intended && *intended != z)) return {};
  const int in = track_.lane_at(me.offset());
  if (in == z) return {};
  const int c = z + (in > z ? 1 : -1);
  const double edge = 0.5 * (track_.lane_offset(z) + track_.lane_offset(c));
  const double back = (track_.lane_offset(z) > edge ? 1.0 : -1.0) * (offset_at_passage(me) - edge);
  if (back >= margin_) return {};
  return c;
}

int LaneGuard::near_edge(const proto::KartState& me, int lane, int neighbour) const {
  if (neighbour < 0 || neighbour >= track_.num_lanes()) return 0;
  const double own = track_.lane_offset(lane);
  const double edge = 0.5 * (own + track_.lane_offset(neighbour));
  const bool up = track_.lane_offset(neighbour) > own;
  const double rate = offset_rate(me);
  const double reach = margin_ + time_ * std::max(0.0, up ? rate : -rate);
  if (up ? me.offset() > edge - reach : me.offset() < edge + reach) return up ? 1 : -1;
  return 0;
}

LaneGuard::Hold LaneGuard::hold(const proto::KartState& me, std::optional<int> intended) const {
  const int z = static_cast<int>(me.lane());
  const int k = static_cast<int>(me.checkpoint());
  if (z < 0 || z >= track_.num_lanes() || !(margin_ > 0.0) || !track_.is_straight(k) || !track_.is_straight(k + 1))
    return {};
  if (const std::optional<int> c = committed_lane(me, intended)) {
    const double rate = offset_rate(me);
    int side = 0;  // the edge it moves towards first, else the other
    for (const int n : {*c - 1, *c + 1})
      if (const int e = near_edge(me, *c, n); e != 0 && (side == 0 || e * rate > 0.0)) side = e;
    return {side, side != 0 ? *c : -1};
  }
  if (guarded(me, intended)) {
    for (const int n : {z - 1, z + 1})
      if (const int side = near_edge(me, z, n)) return {side, z};
    return {};
  }
  if (settling(me, intended)) {
    const int i = *intended;
    if (const int side = near_edge(me, i, i + (i > z ? 1 : -1))) return {side, i};
  }
  return {};
}

}  // namespace pitwall
