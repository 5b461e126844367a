#include "agents/policy/driver.h"

#include <algorithm>

namespace pitwall::policy {

void to_controls(const Action& a, double& throttle, double& steer) {
  steer = std::clamp(a.steer, -1.0, 1.0);
  throttle = a.pedal == Pedal::Brake ? -1.0 : a.pedal == Pedal::Throttle ? 1.0 : 0.0;
}

Action greedy_action(const float* outputs) {
  Action a;
  a.steer = std::clamp(static_cast<double>(outputs[0]), -1.0, 1.0);
  int best = 0;
  for (int i = 1; i < 3; ++i)
    if (outputs[1 + i] > outputs[1 + best]) best = i;
  a.pedal = static_cast<Pedal>(best);
  return a;
}

std::vector<Target> plan_targets(const Track& track, const proto::Plan* plan, const proto::KartState& me, int count,
                                 double fallback_speed) {
  std::vector<Target> out(static_cast<size_t>(count));
  // Without a waypoint for a checkpoint, hold the previous target (at first:
  // the kart's own lane at the fallback speed).
  Target held{track.lane_offset(static_cast<int>(me.lane())), fallback_speed};
  for (int i = 0; i < count; ++i) {
    const uint32_t passed = me.passed() + 1 + static_cast<uint32_t>(i);
    if (plan != nullptr)
      for (const auto& w : plan->waypoints())
        if (w.passed() == passed) {
          held = Target{track.lane_offset(static_cast<int>(w.lane())), w.speed()};
          break;
        }
    out[static_cast<size_t>(i)] = held;
  }
  return out;
}

std::vector<Target> raceline_targets(const Track& track, const RacingLine& line, const proto::KartState& me, int count) {
  std::vector<Target> out(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double s = track.checkpoint(static_cast<int>(me.checkpoint()) + 1 + i).s;
    out[static_cast<size_t>(i)] = Target{line.offset_at(s), line.speed_at(s)};
  }
  return out;
}

std::vector<Target> centre_targets(int count, double top_speed) {
  return std::vector<Target>(static_cast<size_t>(count), Target{0.0, top_speed});
}

}  // namespace pitwall::policy
