#include "agents/parts/targets.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "agents/parts/plan_reader.h"
#include "common/enum_names.h"

namespace pitwall {
namespace {

// The plan's waypoint for each coming passage; without one the previous
// target is held (at first: the kart's own lane at `fallback_speed`).
std::vector<Target> plan_targets(const Track& track, const proto::Plan* plan, const proto::KartState& me, int count,
                                 double fallback_speed) {
  std::vector<Target> out(static_cast<size_t>(count));
  Target held{plan::lane_offset(track, me.lane()), fallback_speed};
  for (int i = 0; i < count; ++i) {
    const uint32_t passed = me.passed() + 1 + static_cast<uint32_t>(i);
    if (plan != nullptr)
      if (const proto::Waypoint* w = plan::waypoint_at(plan->waypoints(), passed))
        held = Target{plan::target_offset(*w, track), w->speed()};
    out[static_cast<size_t>(i)] = held;
  }
  return out;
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

}  // namespace

std::string target_kind_name(TargetKind kind) {
  return enum_name<TargetKind::Checkpoints>(kind, {"plan", "racing line", "checkpoints"});
}

TargetSource::TargetSource(TargetKind kind, const Track& track, const RacingLine* line, double top_speed,
                           double min_lane_radius)
    : kind_(kind), track_(track), line_(line), top_speed_(top_speed), min_lane_radius_(min_lane_radius) {
  if (kind != TargetKind::Checkpoints && line == nullptr)
    throw std::invalid_argument("TargetSource: " + target_kind_name(kind) + " targets need a racing line");
}

std::vector<Target> TargetSource::ahead(const proto::KartState& me, const proto::Plan* plan, int count) const {
  std::vector<Target> out;
  switch (kind_) {
    case TargetKind::Plan:
      out = plan_targets(track_, plan, me, count, line_->speed_at(me.s()));
      break;
    case TargetKind::RacingLine:
      out = raceline_targets(track_, *line_, me, count);
      break;
    case TargetKind::Checkpoints:
      return std::vector<Target>(static_cast<size_t>(count), Target{0.0, top_speed_});
  }
  if (min_lane_radius_ > 0.0) make_drivable(track_, me, me.lateral_limit(), min_lane_radius_, out);
  return out;
}

Target TargetSource::at_passage(const proto::Plan* plan, uint32_t passed, int checkpoint) const {
  switch (kind_) {
    case TargetKind::Plan: {
      const proto::Waypoint* w = plan != nullptr ? plan::waypoint_at(plan->waypoints(), passed) : nullptr;
      if (w != nullptr) return Target{plan::target_offset(*w, track_), w->speed()};
      break;
    }
    case TargetKind::RacingLine: {
      const double s = track_.checkpoint(checkpoint).s;
      return Target{line_->offset_at(s), line_->speed_at(s)};
    }
    case TargetKind::Checkpoints:
      break;
  }
  return Target{0.0, top_speed_};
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

}  // namespace pitwall
