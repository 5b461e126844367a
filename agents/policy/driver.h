// A policy at the wheel: how a kart driven by a trained actor turns world
// states into network inputs and network outputs into kart controls. The
// agents' RL trackers and the training environment both use this, so a
// policy races exactly as it was trained.
//
// Actions (paper-facts, MARL): a continuous steer in [-1, 1] and a discrete
// pedal {brake, coast, throttle}, decided every `decision_ticks` physics
// ticks and held in between. The actor has kOutputs outputs: the steer mean
// and the three pedal logits. Racing takes the mean and the most likely
// pedal; training samples (Gaussian steer, clipped; categorical pedal).
//
// Targets (the `next k waypoints` of the observation) come from one of:
//   plan         the MCTS plan in force (mcts-rl): planned lane and speed at
//                each coming checkpoint;
//   racing line  the racing line's offset and speed at each checkpoint (fixed-rl);
//   centres      the checkpoint centres at top speed (e2e: the track ahead only).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "agents/policy/observation.h"
#include "common/raceline.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall::policy {

constexpr int kOutputs = 4;  // steer mean, logits of brake, coast, throttle

enum class Pedal { Brake = 0, Coast = 1, Throttle = 2 };

struct Action {
  double steer = 0.0;  // [-1, 1] once clipped
  Pedal pedal = Pedal::Coast;
};

struct DriverSpec {
  ObservationSpec observation{.targets = 5, .karts = 4};
  int frames = 8;          // stacked frames, newest first
  int decision_ticks = 4;  // physics ticks per decision (4 at 100 Hz: the paper's 2 at 50 Hz)
  int inputs() const { return frame_size(observation, observation.karts) * frames; }
};

// throttle -1 / 0 / +1 for brake / coast / throttle; steer clipped to [-1, 1].
void to_controls(const Action& a, double& throttle, double& steer);

// The racing action from the actor's outputs: steer mean, most likely pedal.
Action greedy_action(const float* outputs);

// Targets for the checkpoints after the kart's last one (spec.targets of them).
std::vector<Target> plan_targets(const Track& track, const proto::Plan* plan, const proto::KartState& me, int count,
                                 double fallback_speed);
// The tightest radius of the lane at `offset` over the sections before and
// after checkpoint c (0 when both are straight).
double tightest_radius(const Track& track, int c, double offset);

// A plan's targets made drivable (mcts-rl): a target in a corner whose lane
// would turn tighter than `min_radius` (the sections before and after its
// checkpoint) moves out to the nearest lane that does not, or the outermost;
// its speed is capped at the grip limit sqrt(a_lat r) of the lane it ends
// on. mcts-rl uses 12 m (docs/training.md says how it was chosen).
void make_drivable(const Track& track, const proto::KartState& me, double a_lat, double min_radius,
                   std::vector<Target>& targets);

std::vector<Target> raceline_targets(const Track& track, const RacingLine& line, const proto::KartState& me, int count);
std::vector<Target> centre_targets(int count, double top_speed);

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
