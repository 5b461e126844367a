// The appendix's rewards, against values computed by hand from its equations.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <numbers>

#include "tools/train/rewards.h"

using namespace pitwall;
using namespace pitwall::train;

TEST_CASE("per-decision rewards: speed, direction, swerve, wall and kart proximity with the at-fault extra") {
  proto::RewardWeights w;  // defaults: speed 0.07, direction 0.02, swerve 0.5, wall 0.05 (< 1 m), kart 2 + 2 (< 0.5 m)
  StepInput in;
  in.speed = 7.5;
  in.velocity = {7.5, 0.0};
  in.position = {0.0, 0.0};
  in.next_checkpoint = {3.0, 4.0};  // unit direction (0.6, 0.8): velocity . dir = 4.5
  in.on_straight = true;
  in.lane_changes = 4;
  in.lane_change_limit = 3;
  in.range = 20.0;
  in.top_speed = 15.0;
  in.rays.fill(1.0f);
  in.rays[0] = -0.3f / 20.0f;  // a kart 0.3 m dead ahead: at fault
  in.forward[0] = true;
  in.rays[7] = -0.3f / 20.0f;  // a kart 0.3 m to the side
  in.rays[3] = 0.5f / 20.0f;   // a wall 0.5 m away
  in.rays[4] = 2.0f / 20.0f;   // a wall 2 m away: not close
  const StepTerms t = step_reward(w, in);
  CHECK(t.speed == doctest::Approx(0.07 * 0.5));
  CHECK(t.direction == doctest::Approx(0.02 * 4.5 / 15.0));
  CHECK(t.swerve == doctest::Approx(-0.5));
  CHECK(t.wall == doctest::Approx(-0.05));
  CHECK(t.kart == doctest::Approx(-(2.0 + 2.0) - 2.0));
  CHECK(t.total() == doctest::Approx(0.035 + 0.006 - 0.5 - 0.05 - 6.0));

  in.lane_changes = 3;  // at the limit is legal
  CHECK(step_reward(w, in).swerve == 0.0);
  in.on_straight = false;
  in.lane_changes = 9;  // the limit counts on straights only
  CHECK(step_reward(w, in).swerve == 0.0);
}

TEST_CASE("kart proximity measured from the ego's body (kart_gap)") {
  // A 2 m x 0.9 m kart: its body's edge is 1 m ahead of the centre, 0.45 m
  // to the side, min(1 / cos 30, 0.45 / sin 30) = 0.9 m along the 30-degree ray.
  CHECK(body_edge(2.0, 0.9, 0.0) == doctest::Approx(1.0));
  CHECK(body_edge(2.0, 0.9, -90.0) == doctest::Approx(0.45));
  CHECK(body_edge(2.0, 0.9, 30.0) == doctest::Approx(0.9));
  CHECK(body_edge(2.0, 0.9, 60.0) == doctest::Approx(0.45 / std::sin(std::numbers::pi / 3.0)));

  proto::RewardWeights w;  // kart 2, at fault + 2
  StepInput in;
  in.range = 20.0;
  in.rays.fill(1.0f);
  const std::array<double, 9> angles{0, 30, -30, 45, -45, 60, -60, 90, -90};
  for (size_t j = 0; j < 9; ++j) {
    in.edge[j] = body_edge(2.0, 0.9, angles[j]);
    in.forward[j] = std::abs(angles[j]) <= 30.0;
  }
  in.rays[0] = -1.8f / 20.0f;   // 0.8 m gap dead ahead
  in.rays[1] = -1.85f / 20.0f;  // 0.95 m gap at 30 degrees
  in.rays[7] = -1.6f / 20.0f;   // 1.15 m gap to the side
  // From the centre with h = 0.5 m (the default) none of them is close.
  CHECK(step_reward(w, in).kart == 0.0);
  w.set_kart_gap(1.0);
  CHECK(step_reward(w, in).kart == doctest::Approx(-2.0 * (2.0 + 2.0)));
  in.rays[7] = -1.4f / 20.0f;  // 0.95 m to the side: close, not at fault
  CHECK(step_reward(w, in).kart == doctest::Approx(-2.0 * (2.0 + 2.0) - 2.0));
}

TEST_CASE("checkpoint rewards: order, remaining time, target lane and speed, team share, reverse") {
  proto::RewardWeights w;  // base 5, time 10, target 1 + 1, group 2.5 + 5
  CheckpointInput in;
  in.order = 1;  // second to reach it: 0.75
  in.time = 30.0;
  in.time_limit = 120.0;  // (T - t) / T = 0.75
  in.lanes_apart = 1.0;
  in.target_distance = 2.0;  // 1 / 1.3^(1 * 2)
  in.speed = 10.0;
  in.target_speed = 12.0;  // 1 / 1.1^2
  const CheckpointTerms t = checkpoint_reward(w, in);
  CHECK(t.base == doctest::Approx(3.75));
  CHECK(t.time == doctest::Approx(7.5));
  CHECK(t.target == doctest::Approx(1.0 / 1.69 + 1.0 / 1.21));
  CHECK(t.group == doctest::Approx(2.5 * 0.75 + 5.0 * 0.75));
  CHECK(t.reverse == 0.0);

  in.reverse = true;
  const CheckpointTerms r = checkpoint_reward(w, in);
  CHECK(r.reverse == doctest::Approx(-0.5));
  CHECK(r.total() == doctest::Approx(-0.5));  // nothing is earned backwards
  CHECK(r.group == 0.0);

  CHECK(order_factor(0) == 1.0);
  CHECK(order_factor(2) == doctest::Approx(0.6));
  CHECK(order_factor(3) == doctest::Approx(0.4));
  CHECK(order_factor(7) == doctest::Approx(0.4));
}
