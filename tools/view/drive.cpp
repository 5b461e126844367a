#include "tools/view/drive.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace pitwall::view {
namespace {

double clamp1(double v) { return std::clamp(v, -1.0, 1.0); }

double dead(double v, double zone) { return std::abs(v) < zone ? 0.0 : v; }

double approach(double current, double target, double max_step) {
  return current + std::clamp(target - current, -max_step, max_step);
}

std::optional<double> axis(const std::multimap<std::string, std::string>& params, const std::string& key,
                           std::string& error) {
  const auto it = params.find(key);
  if (it == params.end()) return 0.0;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0' || !std::isfinite(v) || std::abs(v) > 1.0) {
    error = key + ": '" + it->second + "' is not a number in [-1, 1]";
    return std::nullopt;
  }
  return v;
}

}  // namespace

Controls drive_target(const DriveInput& in, const DriveRamp& ramp) {
  double throttle = (in.up ? 1.0 : 0.0) - (in.down ? 1.0 : 0.0);
  double steer = (in.left ? 1.0 : 0.0) - (in.right ? 1.0 : 0.0);
  if (in.pad) {
    throttle += dead(in.pad_throttle, ramp.pad_deadzone);
    steer += dead(in.pad_steer, ramp.pad_deadzone);
  }
  return {clamp1(throttle), clamp1(steer)};
}

Controls ramp_towards(const Controls& current, const Controls& target, double dt, const DriveRamp& ramp) {
  dt = std::max(dt, 0.0);
  return {approach(current.throttle, target.throttle, ramp.throttle_per_s * dt),
          approach(current.steer, target.steer, ramp.steer_per_s * dt)};
}

std::optional<DriveInput> parse_drive_input(const std::multimap<std::string, std::string>& params, std::string& error) {
  DriveInput in;
  if (const auto it = params.find("keys"); it != params.end()) {
    for (const char c : it->second) {
      switch (c) {
        case 'u':
          in.up = true;
          break;
        case 'd':
          in.down = true;
          break;
        case 'l':
          in.left = true;
          break;
        case 'r':
          in.right = true;
          break;
        default:
          error = std::string("keys: unknown key '") + c + "' (u, d, l, r)";
          return std::nullopt;
      }
    }
  }
  const auto throttle = axis(params, "pad_throttle", error);
  const auto steer = axis(params, "pad_steer", error);
  if (!throttle || !steer) return std::nullopt;
  in.pad = params.count("pad_throttle") + params.count("pad_steer") > 0;
  in.pad_throttle = *throttle;
  in.pad_steer = *steer;
  return in;
}

void HumanDriver::set_input(const DriveInput& input, double now_s) {
  input_ = input;
  input_time_ = now_s;
}

Controls HumanDriver::next(double now_s, double first_dt) {
  const double dt = last_time_ < 0 ? first_dt : now_s - last_time_;
  last_time_ = now_s;
  const bool fresh = now_s - input_time_ <= ramp_.input_timeout_s;
  current_ = ramp_towards(current_, fresh ? drive_target(input_, ramp_) : Controls{}, dt, ramp_);
  return current_;
}

}  // namespace pitwall::view
