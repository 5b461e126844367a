// The appendix's MARL rewards as pure functions of what a kart sees and did
// (docs/training.md has the formulas; weights in proto::RewardWeights).
#pragma once

#include <Eigen/Core>
#include <array>

#include "proto/train.pb.h"

namespace pitwall::train {

// Per decision, for a racing kart.
struct StepInput {
  double speed = 0.0;              // m/s along the kart's heading
  Eigen::Vector2d velocity{0, 0};  // m/s, world frame
  Eigen::Vector2d position{0, 0};
  Eigen::Vector2d next_checkpoint{0, 0};  // centre of the next checkpoint
  bool on_straight = false;
  int lane_changes = 0;
  int lane_change_limit = 0;
  std::array<float, 9> rays{};    // observation values: d / range, negative for karts, 1 = nothing
  std::array<bool, 9> forward{};  // rays in Theta (pointing ahead: 0, +-30 degrees)
  std::array<double, 9> edge{};   // m from the kart's centre to its body's edge along each ray (body_edge)
  double range = 20.0;
  double top_speed = 15.0;
};

struct StepTerms {
  double speed = 0, direction = 0, swerve = 0, wall = 0, kart = 0;
  double total() const { return speed + direction + swerve + wall + kart; }
};

StepTerms step_reward(const proto::RewardWeights& w, const StepInput& in);

// Distance from the centre of a length x width box to its edge along a ray
// `angle_deg` off its heading.
double body_edge(double length, double width, double angle_deg);

// When a kart passes a checkpoint.
struct CheckpointInput {
  int order = 0;                 // 0: first kart to reach this checkpoint (lap-aware), 1: second, ...
  double time = 0.0;             // race time
  double time_limit = 120.0;     // T
  double lanes_apart = 0.0;      // |a - a'|: lateral distance to the target / lane spacing
  double target_distance = 0.0;  // metres from the kart to the target point
  double speed = 0.0, target_speed = 0.0;
  bool reverse = false;  // passed a checkpoint at or before its last one
};

struct CheckpointTerms {
  double base = 0, time = 0, target = 0, reverse = 0;
  double group = 0;  // the team's shared reward for this checkpoint
  double total() const { return base + time + target + reverse; }
};

// 1, 0.75, 0.6, 0.4 for the first four arrivals; 0.4 after that.
double order_factor(int order);

CheckpointTerms checkpoint_reward(const proto::RewardWeights& w, const CheckpointInput& in);

}  // namespace pitwall::train
