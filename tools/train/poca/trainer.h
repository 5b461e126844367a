// MA-POCA (Cohen et al. 2021, "On the use and misuse of absorbing states in
// multi-agent reinforcement learning"), as ML-Agents implements it and the
// paper trained with, on any VecEnv:
//  - decentralised actors: one actor shared by a group's agents, acting on
//    each agent's own observation;
//  - a centralised critic: V over the group's active agents (attention), and
//    per agent the counterfactual baseline Q(o_i, {o_j, a_j}_{j != i});
//  - agents that reach an absorbing state leave the attention set; their
//    returns bootstrap from the remaining group's V (returns.h);
//  - the clipped PPO objective with the advantage G^lambda - baseline, an
//    entropy bonus, value and baseline regression to G^lambda;
//  - self-play: the opponents of an episode are driven by the current actor
//    (latest_ratio of the episodes) or by a snapshot from a pool.
// Each iteration runs one episode in every env (all envs reset together),
// so a checkpoint between iterations holds the whole state: resuming
// continues bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "proto/policy.pb.h"
#include "proto/train.pb.h"
#include "tools/train/poca/networks.h"
#include "tools/train/vec_env.h"

namespace pitwall::train::poca {

// libtorch's intra-op threads and, when the BLAS under it is OpenBLAS, its
// threads too (BLAS results depend on its thread count).
void set_compute_threads(int threads);

struct TrainerOptions {
  proto::PocaOptions poca;
  proto::SelfPlay self_play;
  uint64_t seed = 1;
  uint64_t max_steps = 8000000;  // learner decisions; the learning rate reaches 0 there
};

// The critic's estimates and POCA's learning targets for a rollout of T
// steps of E envs: group-step n = t * E + e, agent slot n * G + i.
// critic_obs [N, G, C] (normalised), actions [N, G, kActionFeatures], mask
// [N, G]; active and reward per agent slot.
struct Estimates {
  std::vector<double> value;      // V per group-step (over its active agents)
  std::vector<double> baseline;   // b per agent slot
  std::vector<float> returns;     // G^lambda per active agent slot (0 elsewhere)
  std::vector<float> advantages;  // G^lambda - b
};
Estimates estimate(CriticImpl& critic, const torch::Tensor& critic_obs, const torch::Tensor& actions,
                   const torch::Tensor& mask, const std::vector<uint8_t>& active, const std::vector<float>& reward,
                   int T, int E, double gamma, double lambda);

class Trainer {
 public:
  Trainer(VecEnv& env, const TrainerOptions& options);

  // One rollout (an episode in every env) and the PPO epochs on it.
  proto::TrainRecord iterate();

  uint64_t iteration() const { return iteration_; }
  uint64_t steps() const { return steps_; }
  bool finished() const { return steps_ >= options_.max_steps; }

  // Atomic (written beside, then renamed). load() needs the same options and env.
  void save(const std::string& path) const;
  void load(const std::string& path);
  // Starts this run from another run's networks (its checkpoint's actor,
  // critic and input normaliser): a fresh optimiser, learning-rate schedule,
  // step count and self-play pool. The networks must have the same shapes.
  void load_weights(const std::string& checkpoint);

  proto::Policy export_policy() const;
  // Every parameter and optimiser value, flattened (for bit-for-bit comparisons).
  std::vector<float> state_vector() const;
  double wall_seconds() const { return wall_before_ + elapsed_; }

 private:
  struct Snapshot {
    Actor actor{nullptr};
    std::unique_ptr<Normalizer> normalizer;
  };
  struct Sampled {
    std::vector<float> steer, logp;
    std::vector<int> pedal;
  };
  // Samples actions of `rows` observations with `actor`.
  void act(Actor& actor, const Normalizer& norm, const float* obs, int rows, Sampled& out);
  void snapshot();
  // The actor, critic and input normaliser of a checkpoint (load, load_weights).
  void read_networks(torch::serialize::InputArchive& a);

  VecEnv& env_;
  TrainerOptions options_;
  int obs_size_, critic_size_;
  Actor actor_{nullptr};
  Critic critic_{nullptr};
  std::unique_ptr<Normalizer> normalizer_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  std::vector<Snapshot> pool_;
  std::mt19937_64 rng_;
  uint64_t iteration_ = 0, steps_ = 0;
  double wall_before_ = 0.0;  // wall seconds of earlier runs (resume)
  mutable double elapsed_ = 0.0;
};

}  // namespace pitwall::train::poca
