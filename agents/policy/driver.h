// A policy at the wheel: how a kart driven by a trained actor turns world
// states into network inputs and network outputs into kart controls. The
// agents' RL trackers and the training environment both use this, so a
// policy races exactly as it was trained.
//
// Actions (the authors' MARL set-up): a continuous steer in [-1, 1] and a discrete
// pedal {brake, coast, throttle}, decided every `decision_ticks` physics
// ticks and held in between. The actor has kOutputs outputs: the steer mean
// and the three pedal logits. Racing takes the mean and the most likely
// pedal; training samples (Gaussian steer, clipped; categorical pedal).
//
// Targets (the `next k waypoints` of the observation) come from a target
// source (agents/parts/targets.h).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "agents/policy/action.h"
#include "agents/policy/observation.h"
#include "common/controls.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/policy.pb.h"
#include "proto/world.pb.h"

namespace pitwall::policy {

constexpr int kOutputs = 4;  // steer mean, logits of brake, coast, throttle

struct DriverSpec {
  TargetKind targets = TargetKind::Plan;
  ObservationSpec observation{.targets = 5, .karts = 4};
  int frames = 8;          // stacked frames, newest first
  int decision_ticks = 4;  // physics ticks per decision (4 at 100 Hz: the paper's 2 at 50 Hz)
  int inputs() const { return frame_size(observation, observation.karts) * frames; }
};

// throttle -1 / 0 / +1 for brake / coast / throttle; steer clipped to [-1, 1].
Controls to_controls(const Action& a);

// The spec a policy file carries (Policy.driver); throws std::runtime_error
// when it has none (a file from before specs: tools/train's
// `pitwall-train --add-driver-spec` adds it from its provenance).
DriverSpec driver_spec(const proto::Policy& policy);
proto::DriverSpec to_proto(const DriverSpec& spec);

// The racing action from the actor's outputs: steer mean, most likely pedal.
Action greedy_action(const float* outputs);

// One kart's stacked observation, frame by frame.
class Observer {
 public:
  explicit Observer(const DriverSpec& spec)
      : spec_(spec),
        frame_(static_cast<size_t>(frame_size(spec.observation, spec.observation.karts))),
        stack_(static_cast<int>(frame_.size()), spec.frames) {}
  // Observes `ego` in `state` and pushes the frame; returns the stacked input.
  const Eigen::VectorXf& push(const Track& track, const proto::RaceConfig& config, const proto::WorldState& state,
                              int ego, const std::vector<Target>& targets) {
    observe(track, config, state, ego, targets, spec_.observation, frame_.data());
    stack_.push(frame_.data());
    return stack_.stacked();
  }
  const Eigen::VectorXf& stacked() const { return stack_.stacked(); }
  const std::vector<float>& frame() const { return frame_; }
  void reset() { stack_.reset(); }

 private:
  DriverSpec spec_;
  std::vector<float> frame_;
  FrameStack stack_;
};

}  // namespace pitwall::policy
