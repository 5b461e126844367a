#include "agents/policy/driver.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pitwall::policy {

Controls to_controls(const Action& a) {
  Controls c;
  c.steer = std::clamp(static_cast<double>(a.steer), -1.0, 1.0);
  c.throttle = a.pedal == kBrake ? -1.0 : a.pedal == kThrottle ? 1.0 : 0.0;
  return c;
}

namespace {

TargetKind kind_of(proto::DriverSpec::Targets t) {
  switch (t) {
    case proto::DriverSpec::TARGETS_PLAN:
      return TargetKind::Plan;
    case proto::DriverSpec::TARGETS_RACING_LINE:
      return TargetKind::RacingLine;
    case proto::DriverSpec::TARGETS_CENTRES:
      return TargetKind::Checkpoints;
    default:
      break;
  }
  throw std::runtime_error("driver spec: unknown targets " + std::to_string(static_cast<int>(t)));
}

proto::DriverSpec::Targets proto_of(TargetKind k) {
  switch (k) {
    case TargetKind::Plan:
      return proto::DriverSpec::TARGETS_PLAN;
    case TargetKind::RacingLine:
      return proto::DriverSpec::TARGETS_RACING_LINE;
    case TargetKind::Checkpoints:
      return proto::DriverSpec::TARGETS_CENTRES;
  }
  return proto::DriverSpec::TARGETS_PLAN;
}

}  // namespace

DriverSpec driver_spec(const proto::Policy& policy) {
  if (!policy.has_driver()) throw std::runtime_error("no driver spec (pitwall-train --add-driver-spec adds it)");
  const proto::DriverSpec& d = policy.driver();
  if (d.target_count() == 0 || d.karts() == 0 || d.frames() == 0 || d.decision_ticks() == 0 || !(d.range() > 0.0))
    throw std::runtime_error("driver spec: target_count, karts, frames, decision_ticks and range must be positive");
  DriverSpec s;
  s.targets = kind_of(d.targets());
  s.observation.targets = static_cast<int>(d.target_count());
  s.observation.karts = static_cast<int>(d.karts());
  s.observation.range = d.range();
  s.observation.kart_range = d.kart_range();
  s.frames = static_cast<int>(d.frames());
  s.decision_ticks = static_cast<int>(d.decision_ticks());
  return s;
}

proto::DriverSpec to_proto(const DriverSpec& spec) {
  proto::DriverSpec d;
  d.set_targets(proto_of(spec.targets));
  d.set_target_count(static_cast<uint32_t>(spec.observation.targets));
  d.set_karts(static_cast<uint32_t>(spec.observation.karts));
  d.set_frames(static_cast<uint32_t>(spec.frames));
  d.set_decision_ticks(static_cast<uint32_t>(spec.decision_ticks));
  d.set_range(spec.observation.range);
  d.set_kart_range(spec.observation.kart_range);
  return d;
}

Action greedy_action(const float* outputs) {
  Action a;
  a.steer = std::clamp(outputs[0], -1.0f, 1.0f);
  int best = 0;
  for (int i = 1; i < 3; ++i)
    if (outputs[1 + i] > outputs[1 + best]) best = i;
  a.pedal = best;
  return a;
}

}  // namespace pitwall::policy
