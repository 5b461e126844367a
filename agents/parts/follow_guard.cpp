#include "agents/parts/follow_guard.h"

#include <algorithm>
#include <cmath>

#include "common/config.h"
#include "common/rules.h"

namespace pitwall {

const PartSpec kFollowGuardPart{
    "reflex",
    "follow-guard",
    "behind a kart ahead: hold the throttle before the follower's margin is gone",
    {{"follow_guard_time", "1", "closing speed times this time is kept as well, s (0: the guard is off)"},
     {"follow_guard_margin", "0.3", "kept above the rules' required gap (s1 behind), m"},
     {"follow_guard_range", "20", "karts ahead by at most this distance along the track, m"},
     {"follow_guard_side", "0.3", "and closer sideways than the kart's width plus this, m"},
     {"follow_guard_brake", "0.5", "brake fraction while closing under the gap (0 while not closing)"}}};

FollowGuard::FollowGuard(const Track& track, const proto::RaceConfig& config, const Params& params)
    : track_(track),
      rules_(config.rules()),
      length_(config.physics().length()),
      width_(config.physics().width()),
      max_brake_(config.physics().max_brake()),
      time_(params.number("follow_guard_time")),
      margin_(params.number("follow_guard_margin")),
      range_(params.number("follow_guard_range")),
      side_(params.number("follow_guard_side")),
      brake_(params.number("follow_guard_brake")) {
  const std::string& o = params.owner();
  if (!(time_ >= 0.0)) throw ConfigError(o + ": follow_guard_time must be 0 or more");
  if (!(margin_ >= 0.0) || !(range_ > 0.0) || !(side_ >= 0.0))
    throw ConfigError(o + ": follow_guard_margin and follow_guard_side must be 0 or more, follow_guard_range positive");
  if (!(brake_ >= 0.0 && brake_ <= 1.0)) throw ConfigError(o + ": follow_guard_brake must be in [0, 1]");
}

double FollowGuard::required_gap(double ahead, double closing) const {
  const double c = std::max(0.0, closing);
  const double rule = pitwall::required_gap(0.0, ahead, rules_.behind_margin(), rules_.s0(), rules_.s1());
  return rule + margin_ + c * time_ + c * c / (2.0 * max_brake_);
}

std::optional<double> FollowGuard::throttle_cap(const proto::WorldState& state, int index) const {
  if (!(time_ > 0.0)) return std::nullopt;
  const auto& me = state.karts(index);
  std::optional<double> cap;
  for (int i = 0; i < state.karts_size(); ++i) {
    const auto& k = state.karts(i);
    if (i == index || k.finished() || k.dnf()) continue;
    const double ahead = track_.signed_gap(me.s(), k.s());
    if (ahead <= 0.0 || ahead > range_) continue;
    if (std::abs(me.offset() - k.offset()) >= width_ + side_) continue;
    const double closing = me.speed() - k.speed();
    if (ahead - length_ >= required_gap(ahead, closing)) continue;
    const double c = closing > 0.0 ? -brake_ : 0.0;
    cap = cap ? std::min(*cap, c) : c;
  }
  return cap;
}

}  // namespace pitwall
