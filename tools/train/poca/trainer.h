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

// POCA's loss on one minibatch of B group-steps of G agents. The actor's
// outputs and the critic's estimates at the samples, and the rollout's data.
struct LossInputs {
  torch::Tensor actor_out;   // [B, G, 4]: steer mean, 3 pedal logits
  torch::Tensor log_std;     // the steer's log standard deviation (scalar)
  torch::Tensor steer;       // [B, G] the steer sampled in the rollout
  torch::Tensor pedal;       // [B, G] int64, the pedal sampled
  torch::Tensor old_logp;    // [B, G] the log probability of both under the rollout's actor
  torch::Tensor advantages;  // [B, G] G^lambda - baseline
  torch::Tensor returns;     // [B, G] G^lambda
  torch::Tensor mask;        // [B, G] 1 = active agent
  torch::Tensor value;       // [B] the critic's V
  torch::Tensor baseline;    // [B, G] the critic's baselines
};
struct LossWeights {
  double epsilon = 0.2;     // PPO's clip of the probability ratio
  double value_coef = 0.5;  // weight of value and baseline regression
  double beta = 0.0;        // entropy bonus
};
struct Losses {
  torch::Tensor policy;    // -mean over active agents of min(ratio A, clip(ratio) A), A normalised
  torch::Tensor value;     // mean over group-steps of (V - mean active G^lambda)^2
  torch::Tensor baseline;  // mean over active agents of (b - G^lambda)^2
  torch::Tensor entropy;   // mean over active agents of the Gaussian steer's plus the pedal's entropy
  torch::Tensor total;     // policy + value_coef (value + baseline) - beta entropy
};
// The advantages are normalised over the minibatch's active agents
// ((A - mean) / sqrt(var + 1e-8)); inactive slots count nowhere.
Losses poca_loss(const LossInputs& in, const LossWeights& w);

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
  // Starts this run from an exported policy (a committed .policy file): its
  // actor and input normaliser (as if learnt from `count` rows); the critic
  // starts fresh, so the first poca.critic_warmup iterations train the
  // critic only. The actor must have the policy's shapes.
  void load_policy(const proto::Policy& policy, double count);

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
  // What one iteration collects: T steps of every env, in step-major order.
  struct Rollout {
    std::vector<float> obs, steer, logp, reward;
    std::vector<int> pedal;
    std::vector<uint8_t> active;
    int T = 0;
  };
  struct LossSums {
    double policy = 0, value = 0, baseline = 0, entropy = 0;
    int batches = 0;
  };
  // The steps of iterate(): an episode in every env, the PPO epochs on it,
  // the normaliser's update, the iteration's record.
  Rollout roll_out();
  std::vector<int> choose_opponents();  // per env: -1 the current actor, k the pool's k-th
  void act_opponents(const std::vector<int>& opponent, std::vector<AgentAction>& oa);
  LossSums update(Rollout& ro);
  void step(const Losses& l, LossSums& sums);  // one optimiser step on a minibatch's loss
  void learn_normalizer(const Rollout& ro);
  proto::TrainRecord record(const LossSums& sums) const;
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
  std::vector<float> rows_;    // workspace: observations gathered for one actor
  Sampled sampled_opponents_;  // workspace: the opponents' actions
  uint64_t iteration_ = 0, steps_ = 0;
  uint32_t critic_only_ = 0;  // iterations left that train the critic only (load_policy)
  double wall_before_ = 0.0;  // wall seconds of earlier runs (resume)
  mutable double elapsed_ = 0.0;
};

}  // namespace pitwall::train::poca
