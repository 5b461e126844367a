#include <doctest/doctest.h>

#include "tools/view/drive.h"

using namespace pitwall;
using namespace pitwall::view;

TEST_CASE("keys map to throttle and steer: up accelerates, down brakes, left is positive steer") {
  CHECK(drive_target({}).throttle == 0.0);
  CHECK(drive_target({.up = true}).throttle == 1.0);
  CHECK(drive_target({.down = true}).throttle == -1.0);
  CHECK(drive_target({.up = true, .down = true}).throttle == 0.0);
  CHECK(drive_target({.left = true}).steer == 1.0);
  CHECK(drive_target({.right = true}).steer == -1.0);
  const auto both = drive_target({.up = true, .left = true});
  CHECK(both.throttle == 1.0);
  CHECK(both.steer == 1.0);
}

TEST_CASE("gamepad axes add to the keys past the dead zone, clamped to [-1, 1]") {
  DriveInput pad{.pad = true, .pad_throttle = 0.6, .pad_steer = -0.1};
  const auto c = drive_target(pad);
  CHECK(c.throttle == doctest::Approx(0.6));
  CHECK(c.steer == 0.0);  // inside the dead zone
  pad.up = true;
  CHECK(drive_target(pad).throttle == 1.0);
  DriveInput ignored{.pad = false, .pad_throttle = 0.9};
  CHECK(drive_target(ignored).throttle == 0.0);
}

TEST_CASE("the ramp moves at most rate * dt towards the target and stops there") {
  const DriveRamp ramp{.throttle_per_s = 4.0, .steer_per_s = 5.0};
  Controls c{};
  c = ramp_towards(c, {1.0, -1.0}, 0.1, ramp);
  CHECK(c.throttle == doctest::Approx(0.4));
  CHECK(c.steer == doctest::Approx(-0.5));
  c = ramp_towards(c, {1.0, -1.0}, 1.0, ramp);
  CHECK(c.throttle == 1.0);
  CHECK(c.steer == -1.0);
  c = ramp_towards(c, {0.0, 0.0}, 0.05, ramp);
  CHECK(c.throttle == doctest::Approx(0.8));
  CHECK(c.steer == doctest::Approx(-0.75));
}

TEST_CASE("parse_drive_input reads keys and axes and refuses bad values") {
  std::string error;
  auto in = parse_drive_input({{"keys", "ul"}}, error);
  REQUIRE(in);
  CHECK(in->up);
  CHECK(in->left);
  CHECK_FALSE(in->down);
  CHECK_FALSE(in->pad);
  in = parse_drive_input({{"keys", ""}, {"pad_throttle", "-0.5"}, {"pad_steer", "0.25"}}, error);
  REQUIRE(in);
  CHECK(in->pad);
  CHECK(in->pad_throttle == -0.5);
  CHECK(in->pad_steer == 0.25);
  CHECK_FALSE(parse_drive_input({{"keys", "ux"}}, error));
  CHECK(error.find("'x'") != std::string::npos);
  CHECK_FALSE(parse_drive_input({{"pad_steer", "nan"}}, error));
  CHECK_FALSE(parse_drive_input({{"pad_steer", "1.5"}}, error));
  CHECK_FALSE(parse_drive_input({{"pad_throttle", "0.3abc"}}, error));
  CHECK(error.find("pad_throttle") != std::string::npos);
}

TEST_CASE("HumanDriver ramps per state and releases the keys when the page goes quiet") {
  HumanDriver d(DriveRamp{.throttle_per_s = 4.0, .steer_per_s = 5.0, .input_timeout_s = 0.5});
  d.set_input({.up = true, .right = true}, 0.0);
  auto c = d.next(0.0, 0.02);
  CHECK(c.throttle == doctest::Approx(0.08));
  CHECK(c.steer == doctest::Approx(-0.1));
  c = d.next(0.3, 0.02);  // 0.3 s later: full throttle, full right lock
  CHECK(c.throttle == 1.0);
  CHECK(c.steer == -1.0);
  c = d.next(1.0, 0.02);  // no report for 1 s: released, ramping back to 0
  CHECK(c.throttle == 0.0);
  CHECK(c.steer == 0.0);
}
