// A tiny cooperative environment with a known optimum, for the trainer's
// tests. Each env has one group of two agents and no opponents; an episode
// has 10 steps, agent 1 finishes (absorbing) after step 5.
//   observation (4): own target x (+-1), the teammate's, step / 10, 1
//   reward per step: 1 - |clip(steer) - x| / 2, + 0.5 when pedal == 2,
//                    + 0.2 team reward to every active agent
// The best policy (steer = x, pedal 2) earns 1.7 a step: 17 for agent 0 and
// 8.5 for agent 1, 12.75 per agent episode.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include "tools/train/vec_env.h"

namespace pitwall::train::test {

class ToyEnv final : public VecEnv {
 public:
  static constexpr double kOptimum = 12.75;
  explicit ToyEnv(int envs) : envs_(envs) { allocate(); }
  int envs() const override { return envs_; }
  int learners() const override { return 2; }
  int opponents() const override { return 0; }
  int obs_size() const override { return 4; }
  void reset(uint64_t seed) override {
    rng_.seed(seed);
    x_.assign(static_cast<size_t>(envs_ * 2), 0.0f);
    for (auto& x : x_) x = std::bernoulli_distribution(0.5)(rng_) ? 1.0f : -1.0f;
    t_ = 0;
    ret_.assign(static_cast<size_t>(envs_ * 2), 0.0);
    std::fill(over.begin(), over.end(), 0);
    std::fill(active.begin(), active.end(), 1);
    write_obs();
  }
  void step(const std::vector<AgentAction>& a, const std::vector<AgentAction>&) override {
    for (int k = 0; k < envs_ * 2; ++k) {
      reward[static_cast<size_t>(k)] = 0.0f;
      if (!active[static_cast<size_t>(k)]) continue;
      const double steer = std::clamp(static_cast<double>(a[static_cast<size_t>(k)].steer), -1.0, 1.0);
      const double r = 1.0 - std::abs(steer - x_[static_cast<size_t>(k)]) / 2.0 +
                       (a[static_cast<size_t>(k)].pedal == 2 ? 0.5 : 0.0) + 0.2;
      reward[static_cast<size_t>(k)] = static_cast<float>(r);
      ret_[static_cast<size_t>(k)] += r;
    }
    ++t_;
    for (int e = 0; e < envs_; ++e) {
      active[static_cast<size_t>(e * 2 + 1)] = t_ < 5 ? 1 : 0;
      active[static_cast<size_t>(e * 2)] = t_ < 10 ? 1 : 0;
      over[static_cast<size_t>(e)] = t_ >= 10 ? 1 : 0;
    }
    for (auto& x : x_) x = std::bernoulli_distribution(0.5)(rng_) ? 1.0f : -1.0f;
    write_obs();
  }
  EpisodeStats stats() const override {
    EpisodeStats s;
    for (double r : ret_) s.return_sum += r;
    s.episodes = envs_ * 2;
    s.length_sum = envs_ * (10.0 + 5.0);
    return s;
  }

 private:
  void write_obs() {
    for (int e = 0; e < envs_; ++e)
      for (int i = 0; i < 2; ++i) {
        float* o = &obs[static_cast<size_t>((e * 2 + i) * 4)];
        o[0] = x_[static_cast<size_t>(e * 2 + i)];
        o[1] = x_[static_cast<size_t>(e * 2 + 1 - i)];
        o[2] = static_cast<float>(t_) / 10.0f;
        o[3] = 1.0f;
      }
  }
  int envs_;
  std::mt19937_64 rng_;
  std::vector<float> x_;
  std::vector<double> ret_;
  int t_ = 0;
};

}  // namespace pitwall::train::test
