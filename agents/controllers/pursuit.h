// Shared waypoint-tracking helpers: pure pursuit steering, proportional
// speed control, a grip- and braking-limited speed along a path with a
// varying lateral offset, and backing off behind a kart ahead.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <initializer_list>
#include <limits>
#include <string_view>

#include "agents/parts/params.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/world.pb.h"

namespace pitwall::pursuit {

// The parameters of the pursuit speed profile and following, shared by the
// trackers that use it (lane-pursuit, waypoint-pursuit): grip_margin,
// brake_margin, lookahead_base, lookahead_gain, speed_gain, max_speed,
// follow_gap.
const std::vector<ParamSpec>& profile_params();
// The profile parameters `names`, for a part that declares only some of them.
std::vector<ParamSpec> profile_params(std::initializer_list<std::string_view> names);

// The `lane` parameter of a tracker that holds a lane: -1 (not given) for the
// lane the kart is in at its first state; a lane the track lacks is a
// ConfigError naming `part`.
int held_lane(const Params& params, const Track& track, std::string_view part);

// Those parameters' values, read once from a tracker's Params.
struct Profile {
  double grip_margin, brake_margin, lookahead_base, lookahead_gain, speed_gain, max_speed, follow_gap;

  // Reads every profile parameter; max_speed defaults to and is capped at the top speed.
  static Profile read(const Params& params, const proto::Physics& physics);
  // The pursuit point's distance ahead at speed v (standstill when reversing).
  double lookahead(double v) const;
  // The braking deceleration the speed targets use, m/s^2.
  double brake(const proto::Physics& physics) const;
};

// Pure pursuit to `target`: curvature 2 sin(alpha) / distance (distance at
// least 0.5 m), steer = curvature * min_turn_radius clamped to [-1, 1].
double steer_to(const proto::KartState& me, const Eigen::Vector2d& target, double min_turn_radius);

// Proportional throttle towards `target` m/s, clamped to [-1, 1].
double throttle_to(double speed, double target, double gain);

// Highest speed now such that, for every point x metres ahead (x = 0, step,
// ... up to `reach`) on the path at lateral offset offset_at(x), the kart can
// still brake (at `brake` m/s^2) to that point's grip limit
// sqrt(a_lat / kappa) (kappa the path curvature from the track's radius at
// that offset; no limit on straights), capped at `top`.
double grip_limited_speed(const Track& track, double s, const std::function<double(double)>& offset_at, double a_lat,
                          double brake, double top, double reach, double step = 1.0);

// The speed cap behind the nearest kart ahead within `gap` metres (plus a
// kart length) whose lateral offset is within a kart width + 0.6 m of ours:
// its speed + 0.5 * (room left), never below 0. Returns `target` when no kart is there.
// `path_offset` (when given) widens the corridor to the offset the kart is
// steering to, so a kart in the lane it is moving into also counts.
double follow_limit(const Track& track, const proto::WorldState& state, int index, const proto::Physics& physics,
                    double gap, double target, double path_offset = std::numeric_limits<double>::quiet_NaN());

// The lateral target, held at the kart's own offset when a kart alongside
// (within a kart length + 1.5 m along the track) is on the side it would move
// to and within a kart width + 0.8 m laterally: no sideswipes.
double hold_beside(const Track& track, const proto::WorldState& state, int index, const proto::Physics& physics,
                   double target_offset);

}  // namespace pitwall::pursuit
