#include "agents/parts/plan_reader.h"

#include <algorithm>
#include <cmath>

namespace pitwall::plan {

const proto::Waypoint* waypoint_at(const Waypoints& waypoints, uint32_t passed) {
  for (const auto& w : waypoints)
    if (w.passed() == passed) return &w;
  return nullptr;
}

const Waypoints* waypoints_of(const proto::Plan& plan, uint32_t kart) {
  if (plan.kart() == kart) return &plan.waypoints();
  const Waypoints* out = nullptr;
  for (const auto& kp : plan.others())
    if (kp.kart() == kart) out = &kp.waypoints();
  return out;
}

double lane_offset(const Track& track, uint32_t lane) {
  const uint32_t last = static_cast<uint32_t>(std::max(0, track.num_lanes() - 1));
  return track.lane_offset(static_cast<int>(std::min(lane, last)));
}

double target_offset(const proto::Waypoint& w, const Track& track) {
  if (w.racing_line() && std::isfinite(w.offset()))
    return std::clamp(w.offset(), -track.width() / 2, track.width() / 2);
  return lane_offset(track, w.lane());
}

}  // namespace pitwall::plan
