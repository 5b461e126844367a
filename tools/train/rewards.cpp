#include "tools/train/rewards.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/rules.h"

namespace pitwall::train {

StepTerms step_reward(const proto::RewardWeights& w, const StepInput& in) {
  StepTerms t;
  t.speed = w.speed() * in.speed / in.top_speed;
  const Eigen::Vector2d to = in.next_checkpoint - in.position;
  if (to.norm() > 1e-9) t.direction = w.direction() * in.velocity.dot(to.normalized()) / in.top_speed;
  if (!lane_changes_legal(in.lane_changes, in.on_straight, in.lane_change_limit)) t.swerve = -w.swerve();
  const double wall_h = w.wall_distance() / in.range, kart_h = w.kart_distance() / in.range;
  for (size_t j = 0; j < in.rays.size(); ++j) {
    const double v = in.rays[j];
    if (v > 0.0 && v < 1.0 && v < wall_h) t.wall -= w.wall();
    const double h = w.kart_gap() > 0.0 ? (w.kart_gap() + in.edge[j]) / in.range : kart_h;
    if (v < 0.0 && -v < h) t.kart -= w.kart() + (in.forward[j] ? w.kart_at_fault() : 0.0);
  }
  return t;
}

double body_edge(double length, double width, double angle_deg) {
  const double a = angle_deg * std::numbers::pi / 180.0;
  const double c = std::abs(std::cos(a)), s = std::abs(std::sin(a));
  return std::min(c > 1e-12 ? length / 2.0 / c : 1e300, s > 1e-12 ? width / 2.0 / s : 1e300);
}

double order_factor(int order) {
  static constexpr std::array<double, 4> f{1.0, 0.75, 0.6, 0.4};
  return f[static_cast<size_t>(std::clamp(order, 0, 3))];
}

CheckpointTerms checkpoint_reward(const proto::RewardWeights& w, const CheckpointInput& in) {
  CheckpointTerms t;
  if (in.reverse) {
    t.reverse = -w.reverse();
    return t;  // nothing earned for passing a checkpoint backwards
  }
  const double f = order_factor(in.order);
  const double remaining = std::max(0.0, (in.time_limit - in.time) / in.time_limit);
  t.base = w.checkpoint_base() * f;
  t.time = w.checkpoint_time() * remaining;
  t.target = w.target_lane() / std::pow(1.3, in.lanes_apart * in.target_distance) +
             w.target_speed() / std::pow(1.1, std::abs(in.speed - in.target_speed));
  t.group = w.group_checkpoint_base() * f + w.group_checkpoint_time() * remaining;
  return t;
}

}  // namespace pitwall::train
