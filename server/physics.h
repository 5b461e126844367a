// Box2D kart physics: a top-down kart with a longitudinal drive/brake model,
// a lateral grip limit that falls with tyre wear, and walls. Knows walls as
// polylines, not tracks.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <utility>
#include <vector>

#include "common/controls.h"
#include "proto/config.pb.h"

namespace pitwall::sim {


// Kinematic state of one kart after a step.
struct KartDynamics {
  Eigen::Vector2d position{0, 0};
  double heading = 0.0;        // rad
  double speed = 0.0;          // signed forward speed, m/s
  double lateral_speed = 0.0;  // m/s, positive left
  double yaw_rate = 0.0;       // rad/s
  double wear = 0.0;           // tyre wear proportion [0, 1]
  double lateral_limit = 0.0;  // m/s^2 at the current wear
  double yaw_integral = 0.0;   // S: accumulated |yaw rate| dt, rad
};

// Tyre model (the authors' code): grip factor 4 exp(-S / scale) floored at 1,
// wear = (4 - factor) / 3; lateral limit ((1 - wear)(max_g - min_g) + min_g) g.
double wear_from_yaw_integral(const proto::Physics& p, double yaw_integral);
double yaw_integral_for_wear(const proto::Physics& p, double wear);  // inverse, for the start state
double lateral_limit(const proto::Physics& p, double wear);          // m/s^2

class PhysicsWorld {
 public:
  // Each wall loop is a closed polyline (the first point is not repeated).
  PhysicsWorld(const proto::Physics& params, const std::vector<std::vector<Eigen::Vector2d>>& wall_loops);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  // Returns the kart's index (0, 1, ...). Starts at rest.
  int add_kart(const Eigen::Vector2d& position, double heading, double initial_wear);
  int num_karts() const;

  void set_command(int kart, const Controls& cmd);  // held until changed
  // An inactive kart (finished, retired) leaves the world: it neither moves
  // nor collides. Its last state stays readable.
  void set_active(int kart, bool active);
  void step(double dt);

  KartDynamics state(int kart) const;
  // Closest distance between the bodies of two karts (0 when touching).
  double gap(int a, int b) const;

  // Contacts touching at the end of the last step: kart pairs (a < b) and
  // karts touching a wall.
  const std::vector<std::pair<int, int>>& kart_contacts() const;
  const std::vector<int>& wall_contacts() const;

  const proto::Physics& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pitwall::sim
