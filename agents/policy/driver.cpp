#include "agents/policy/driver.h"

#include <algorithm>
#include <cmath>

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

double tightest_radius(const Track& track, int c, double offset) {
  double r = 0.0;
  for (int k : {c - 1, c}) {
    const auto& cp = track.checkpoint(k);
    const double rk = track.radius_at(cp.s + 0.5 * cp.length, offset);
    if (rk > 0.0 && (r == 0.0 || rk < r)) r = rk;
  }
  return r;
}

void make_drivable(const Track& track, const proto::KartState& me, double a_lat, double min_radius,
                   std::vector<Target>& targets) {
  for (size_t i = 0; i < targets.size(); ++i) {
    const int c = static_cast<int>(me.checkpoint()) + 1 + static_cast<int>(i);
    Target& t = targets[i];
    double r = tightest_radius(track, c, t.offset);
    if (r > 0.0 && r < min_radius) {
      // Lanes ordered from the target's outward: the side where the radius grows.
      const double step = tightest_radius(track, c, t.offset + 0.1) > r ? 1.0 : -1.0;
      std::vector<double> lanes = track.lane_offsets();
      std::sort(lanes.begin(), lanes.end(), [&](double a, double b) { return step > 0 ? a < b : a > b; });
      for (double o : lanes) {
        if ((o - t.offset) * step <= 0.0) continue;
        t.offset = o;
        r = tightest_radius(track, c, o);
        if (r >= min_radius) break;
      }
    }
    if (r > 0.0) t.speed = std::min(t.speed, std::sqrt(a_lat * r));
  }
}

std::vector<Target> raceline_targets(const Track& track, const RacingLine& line, const proto::KartState& me,
                                     int count) {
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
