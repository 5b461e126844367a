// What the MA-POCA trainer trains on: a batch of environments stepped
// together, each with one learning team (the POCA group: `learners` agents
// sharing the actor) and optionally `opponents` driven by a frozen policy
// (self-play). The trainer knows nothing else about the problem; the racing
// environment (racing_env.h) and the test's toy environment implement this.
//
// Protocol: reset(seed) starts a new episode in every env; then, until
// every env is over, the trainer reads obs/active, acts for the active
// agents and calls step(). After step(), reward holds each learner's reward
// for that step (its own plus its team's shared reward) and obs/active the
// next observation; a learner that finished (absorbing state) turns
// inactive; over[e] turns true when env e's episode has ended.
#pragma once

#include <cstdint>
#include <vector>

#include "agents/policy/action.h"

namespace pitwall::train {

// The policy's action (agents/policy/action.h): the sampled (unclipped)
// steer and the pedal 0..2.
using AgentAction = policy::Action;

struct EpisodeStats {
  double return_sum = 0.0;  // summed over learners' episodes
  double length_sum = 0.0;  // decisions
  double checkpoints = 0.0;
  double collisions = 0.0;    // charged to the learner (at fault)
  double track_limits = 0.0;  // wall contacts charged to the learner
  int finished = 0;           // learners that reached an absorbing state by finishing
  int episodes = 0;           // learner episodes counted
};

class VecEnv {
 public:
  virtual ~VecEnv() = default;
  virtual int envs() const = 0;
  virtual int learners() const = 0;
  virtual int opponents() const = 0;
  virtual int obs_size() const = 0;
  // The critic sees the first critic_obs_size() values of each observation
  // (the racing env: the newest frame of the stack; the actor sees all of it).
  virtual int critic_obs_size() const { return obs_size(); }
  virtual void reset(uint64_t seed) = 0;
  virtual void step(const std::vector<AgentAction>& learner_actions,
                    const std::vector<AgentAction>& opponent_actions) = 0;
  // Ended episodes' learner statistics since the last reset().
  virtual EpisodeStats stats() const = 0;

  // [envs x learners x obs_size], [envs x learners] (1 = acts this step), likewise for opponents.
  std::vector<float> obs, opponent_obs;
  std::vector<uint8_t> active, opponent_active;
  std::vector<float> reward;  // [envs x learners], the last step's
  std::vector<uint8_t> over;  // [envs]

  bool all_over() const {
    for (uint8_t o : over)
      if (!o) return false;
    return true;
  }

 protected:
  void allocate() {
    const size_t e = static_cast<size_t>(envs());
    obs.assign(e * static_cast<size_t>(learners() * obs_size()), 0.0f);
    opponent_obs.assign(e * static_cast<size_t>(opponents() * obs_size()), 0.0f);
    active.assign(e * static_cast<size_t>(learners()), 0);
    opponent_active.assign(e * static_cast<size_t>(opponents()), 0);
    reward.assign(e * static_cast<size_t>(learners()), 0.0f);
    over.assign(e, 0);
  }
};

}  // namespace pitwall::train
