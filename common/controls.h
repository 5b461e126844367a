// Kart controls: one type from the wire (proto::Control) through agents,
// trackers and the training environment to the physics.
#pragma once

namespace pitwall {

struct Controls {
  // [-1, 1]: > 0 accelerates (fraction of max_accel), < 0 brakes (fraction of
  // max_brake) and reverses once stopped.
  double throttle = 0.0;
  // [-1, 1]: path curvature as a fraction of 1 / min_turn_radius, positive left.
  double steer = 0.0;
};

}  // namespace pitwall
