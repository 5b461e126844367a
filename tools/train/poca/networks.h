// MA-POCA's networks in libtorch: the decentralised actor (what agents race
// with, exported to proto::Policy) and the centralised critic with attention
// over the group's active agents, which gives both the group value V and
// each agent's counterfactual baseline.
#pragma once

#include <torch/torch.h>

#include "proto/policy.pb.h"

namespace pitwall::train::poca {

// Running mean and variance of the observations (Chan et al. parallel
// update, in double); applied as clamp((x - mean) / sqrt(var + eps), +-clip).
class Normalizer {
 public:
  Normalizer(int size, double clip);
  void update(const float* rows, int count);  // count rows of size()
  torch::Tensor apply(const torch::Tensor& x) const;
  int size() const { return static_cast<int>(mean_.size()); }
  void save(torch::serialize::OutputArchive& a, const std::string& key) const;
  void load(torch::serialize::InputArchive& a, const std::string& key);
  void to_proto(proto::Normalizer& out) const;
  // The running statistics of an exported normaliser, as if learnt from
  // `count` rows (a large count keeps them where they are).
  void from_proto(const proto::Normalizer& in, double count);
  static constexpr double kEpsilon = 1e-5;

 private:
  void refresh();
  std::vector<double> mean_, m2_;
  double count_ = 0.0;
  double clip_;
  torch::Tensor mean_t_, inv_std_t_;
};

// obs -> [steer mean, 3 pedal logits]; log_std of the steer is a parameter.
struct ActorImpl : torch::nn::Module {
  ActorImpl(int inputs, int hidden, int layers, double init_log_std, double init_last_logit_bias = 0.0);
  torch::Tensor forward(const torch::Tensor& x);  // normalised inputs
  torch::nn::Sequential body{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(Actor);

// Layers of an actor in export order (for proto::Policy).
void export_actor(Actor& actor, const Normalizer& normalizer, proto::Policy& out);
// The inverse: an exported policy's layers into `actor` and its normaliser
// into `normalizer` (as if learnt from `count` rows). The steer's log_std is
// not exported and stays as it is. Throws std::invalid_argument when the
// shapes or activations differ from the actor's.
void import_actor(const proto::Policy& in, double count, Actor& actor, Normalizer& normalizer);

// Actions as the critic sees them: clipped steer and the pedal one-hot.
constexpr int kActionFeatures = 4;
torch::Tensor action_features(const torch::Tensor& steer, const torch::Tensor& pedal);

struct CriticImpl : torch::nn::Module {
  CriticImpl(int inputs, int hidden);
  // obs [B, G, D] (normalised), mask [B, G] (1 = active): V [B].
  torch::Tensor value(const torch::Tensor& obs, const torch::Tensor& mask);
  // obs [B, G, D], actions [B, G, kActionFeatures], mask [B, G]: baseline of
  // every agent [B, G] (computed for inactive slots too; ignore them).
  torch::Tensor baseline(const torch::Tensor& obs, const torch::Tensor& actions, const torch::Tensor& mask);

  torch::Tensor attend(const torch::Tensor& entities, const torch::Tensor& mask);  // [B, G, C], [B, G] -> [B]

  torch::nn::Sequential obs_encoder{nullptr}, obs_action_encoder{nullptr};
  torch::nn::Linear query{nullptr}, key{nullptr}, val{nullptr}, mix{nullptr};
  torch::nn::LayerNorm norm{nullptr};
  torch::nn::Sequential head{nullptr};
  int hidden;
};
TORCH_MODULE(Critic);

}  // namespace pitwall::train::poca
