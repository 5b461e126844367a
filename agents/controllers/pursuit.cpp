#include "agents/controllers/pursuit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/config.h"

namespace pitwall::pursuit {

double steer_to(const proto::KartState& me, const Eigen::Vector2d& target, double min_turn_radius) {
  const Eigen::Vector2d rel = target - Eigen::Vector2d(me.x(), me.y());
  const double alpha = std::atan2(rel.y(), rel.x()) - me.heading();
  const double curvature = 2.0 * std::sin(alpha) / std::max(rel.norm(), 0.5);
  return std::clamp(curvature * min_turn_radius, -1.0, 1.0);
}

double throttle_to(double speed, double target, double gain) { return std::clamp(gain * (target - speed), -1.0, 1.0); }

double grip_limited_speed(const Track& track, double s, const std::function<double(double)>& offset_at, double a_lat,
                          double brake, double top, double reach, double step) {
  double v = top;
  for (double x = 0.0; x <= reach + 1e-9; x += step) {
    // Curvature over the kart's length around the point, so a corner entry counts.
    double kappa = 0.0;
    const double o = offset_at(x);
    for (double dx = -1.0; dx <= 1.0; dx += 1.0) {
      const double r = track.radius_at(s + x + dx, o);
      if (r > 0.0) kappa = std::max(kappa, 1.0 / r);
    }
    if (kappa <= 0.0) continue;
    const double limit = std::sqrt(a_lat / kappa);
    v = std::min(v, std::sqrt(limit * limit + 2.0 * brake * x));
  }
  return v;
}

double follow_limit(const Track& track, const proto::WorldState& state, int index, const proto::Physics& physics,
                    double gap, double target, double path_offset) {
  const auto& me = state.karts(index);
  const double lo = std::isnan(path_offset) ? me.offset() : std::min(me.offset(), path_offset);
  const double hi = std::isnan(path_offset) ? me.offset() : std::max(me.offset(), path_offset);
  const double half = physics.width() + 0.6;
  for (int j = 0; j < state.karts_size(); ++j) {
    if (j == index) continue;
    const auto& other = state.karts(j);
    if (other.finished() || other.dnf()) continue;
    const double ahead = track.forward_distance(me.s(), other.s());
    if (ahead > 0.0 && ahead < gap + physics.length() && other.offset() > lo - half && other.offset() < hi + half) {
      const double room = ahead - physics.length() - 1.0;
      target = std::min(target, std::max(0.0, other.speed() + 0.5 * room));
    }
  }
  return target;
}

double hold_beside(const Track& track, const proto::WorldState& state, int index, const proto::Physics& physics,
                   double target_offset) {
  const auto& me = state.karts(index);
  const double move = target_offset - me.offset();
  if (std::abs(move) < 0.2) return target_offset;
  for (int j = 0; j < state.karts_size(); ++j) {
    if (j == index) continue;
    const auto& other = state.karts(j);
    if (other.finished() || other.dnf()) continue;
    const double along = track.signed_gap(me.s(), other.s());
    if (std::abs(along) > physics.length() + 1.5) continue;
    const double side = other.offset() - me.offset();
    if (side * move > 0.0 && std::abs(side) < physics.width() + 0.8) return me.offset();
  }
  return target_offset;
}

const std::vector<ParamSpec>& profile_params() {
  static const std::vector<ParamSpec> params{
      {"grip_margin", "0.85", "fraction of the lateral limit the speed profile uses"},
      {"brake_margin", "0.6", "fraction of the braking limit the speed profile uses"},
      {"lookahead_base", "2.5", "pursuit point ahead at standstill, m"},
      {"lookahead_gain", "0.25", "pursuit point ahead per m/s, s"},
      {"speed_gain", "0.6", "throttle per m/s of speed error"},
      {"max_speed", "top speed", "speed cap, m/s"},
      {"follow_gap", "6", "back off behind a kart closer than this in the corridor, m"}};
  return params;
}

std::vector<ParamSpec> profile_params(std::initializer_list<std::string_view> names) {
  std::vector<ParamSpec> out;
  for (const std::string_view name : names) {
    const auto& all = profile_params();
    const auto it = std::find_if(all.begin(), all.end(), [&](const ParamSpec& p) { return p.name == name; });
    if (it == all.end()) throw std::logic_error("no profile parameter " + std::string(name));
    out.push_back(*it);
  }
  return out;
}

int held_lane(const Params& params, const Track& track, std::string_view part) {
  const auto lane = static_cast<int>(params.integer("lane", -1));
  if (lane >= track.num_lanes())
    throw ConfigError(std::string(part) + ": lane " + std::to_string(lane) + " does not exist");
  return lane;
}

Profile Profile::read(const Params& p, const proto::Physics& physics) {
  return Profile{p.number("grip_margin"),    p.number("brake_margin"),
                 p.number("lookahead_base"), p.number("lookahead_gain"),
                 p.number("speed_gain"),     std::min(p.number("max_speed", physics.top_speed()), physics.top_speed()),
                 p.number("follow_gap")};
}

double Profile::lookahead(double v) const { return lookahead_base + lookahead_gain * std::max(v, 0.0); }

double Profile::brake(const proto::Physics& physics) const { return brake_margin * physics.max_brake(); }

}  // namespace pitwall::pursuit
