// A policy's action, one type for the racing agents and the trainer
// (the authors' MARL set-up): a continuous steer and a discrete pedal. In training
// the steer is the sampled (unclipped) Gaussian action; racing takes the
// actor's mean. No dependencies: the trainer's environment interface
// (tools/train/vec_env.h) includes it.
#pragma once

namespace pitwall::policy {

// The discrete pedal action, by index.
enum Pedal : int { kBrake = 0, kCoast = 1, kThrottle = 2 };

struct Action {
  float steer = 0.0f;  // clipped to [-1, 1] when applied
  int pedal = kCoast;  // Pedal, 0..2
};

}  // namespace pitwall::policy
