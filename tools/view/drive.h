// The human driver's input: the page's keys (arrows or WASD) and gamepad
// axes, mapped to kart controls with a small ramp. The only place where
// keys become throttle and steer.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "common/controls.h"

namespace pitwall::view {

// What the page reports for one kart: which keys are held and, when a
// gamepad is present, its axes in [-1, 1] (throttle positive forwards,
// steer positive left).
struct DriveInput {
  bool up = false, down = false, left = false, right = false;
  bool pad = false;
  double pad_throttle = 0.0, pad_steer = 0.0;
};

struct DriveRamp {
  double throttle_per_s = 4.0;   // full throttle from rest in 0.25 s
  double steer_per_s = 5.0;      // full lock in 0.2 s
  double pad_deadzone = 0.15;    // axes inside this are 0
  double input_timeout_s = 0.5;  // no report for this long: every key released
};

// The controls the input asks for: up/down = +1/-1 throttle, left/right =
// +1/-1 steer (positive left); a gamepad's axes (past the dead zone) add to
// the keys; clamped to [-1, 1].
Controls drive_target(const DriveInput& input, const DriveRamp& ramp = {});

// One step of at most rate * dt from `current` towards `target`.
Controls ramp_towards(const Controls& current, const Controls& target, double dt, const DriveRamp& ramp = {});

// The page's report as query parameters: keys=<letters of u, d, l, r held>,
// and optionally pad_throttle, pad_steer (numbers in [-1, 1]). nullopt with
// `error` set when a value is not a finite number in range.
std::optional<DriveInput> parse_drive_input(const std::multimap<std::string, std::string>& params, std::string& error);

// One kart's driver: the latest input (released after input_timeout_s
// without a report) ramped into controls once per state message.
class HumanDriver {
 public:
  explicit HumanDriver(DriveRamp ramp = {}) : ramp_(ramp) {}
  void set_input(const DriveInput& input, double now_s);
  // Controls for a state at wall time `now_s`; dt is the time since the
  // previous call (the first call ramps from rest over `first_dt`).
  Controls next(double now_s, double first_dt);
  const Controls& current() const { return current_; }

 private:
  DriveRamp ramp_;
  DriveInput input_;
  double input_time_ = -1e9;
  double last_time_ = -1.0;
  Controls current_;
};

}  // namespace pitwall::view
