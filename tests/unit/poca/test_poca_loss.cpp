// POCA's loss, poca_loss(), against values computed by hand on one
// group-step of two agents.
// libtorch first: its c10 logging header defines a CHECK macro (abort on
// failure) that would otherwise silently replace doctest's.
#include "tools/train/poca/trainer.h"
#undef CHECK
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace pitwall::train::poca;

namespace {

// Both agents: steer mean 0 and uniform pedal logits, log_std 0, the steer
// taken was 0, so each agent's log probability is L = -ln(2 pi)/2 - ln 3.
// Agent 0's old probability was half of it (ratio 2), agent 1's the same
// (ratio 1). Advantages 1 and -1, returns 2 and 4, V = 3.5, baselines 1 and 4.
LossInputs two_agents(float mask1) {
  const double L = -0.5 * std::log(2.0 * std::numbers::pi) - std::log(3.0);
  LossInputs in;
  in.actor_out = torch::zeros({1, 2, 4});
  in.log_std = torch::zeros({1});
  in.steer = torch::zeros({1, 2});
  in.pedal = torch::tensor({0, 2}, torch::kInt64).view({1, 2});
  in.old_logp = torch::tensor({static_cast<float>(L - std::log(2.0)), static_cast<float>(L)}).view({1, 2});
  in.advantages = torch::tensor({1.0f, -1.0f}).view({1, 2});
  in.returns = torch::tensor({2.0f, 4.0f}).view({1, 2});
  in.mask = torch::tensor({1.0f, mask1}).view({1, 2});
  in.value = torch::tensor({3.5f});
  in.baseline = torch::tensor({1.0f, 4.0f}).view({1, 2});
  return in;
}

const LossWeights kWeights{0.2, 0.5, 0.01};
// Gaussian entropy with sigma 1 plus the uniform pedal's: 0.5 + ln(2 pi)/2 + ln 3.
const double kEntropy = 0.5 + 0.5 * std::log(2.0 * std::numbers::pi) + std::log(3.0);

}  // namespace

TEST_CASE("poca_loss by hand: clipped ratio, normalised advantages, value and baseline regression") {
  const Losses l = poca_loss(two_agents(1.0f), kWeights);
  // Advantages normalised to +-1 (mean 0, variance 1); agent 0: min(2 * 1, 1.2 * 1) = 1.2,
  // agent 1: min(1 * -1, 1 * -1) = -1; policy = -(1.2 - 1) / 2.
  CHECK(l.policy.item<double>() == doctest::Approx(-0.1).epsilon(1e-6));
  CHECK(l.entropy.item<double>() == doctest::Approx(kEntropy).epsilon(1e-6));
  // V target: the mean return of the active agents, 3; (3.5 - 3)^2.
  CHECK(l.value.item<double>() == doctest::Approx(0.25).epsilon(1e-6));
  // ((1 - 2)^2 + (4 - 4)^2) / 2.
  CHECK(l.baseline.item<double>() == doctest::Approx(0.5).epsilon(1e-6));
  CHECK(l.total.item<double>() == doctest::Approx(-0.1 + 0.5 * 0.75 - 0.01 * kEntropy).epsilon(1e-6));
}

TEST_CASE("poca_loss: an inactive agent counts in no term") {
  LossInputs in = two_agents(0.0f);
  const Losses l = poca_loss(in, kWeights);
  // The one active advantage normalises to 0.
  CHECK(l.policy.item<double>() == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(l.entropy.item<double>() == doctest::Approx(kEntropy).epsilon(1e-6));
  CHECK(l.value.item<double>() == doctest::Approx(2.25).epsilon(1e-6));  // target 2: agent 0 alone
  CHECK(l.baseline.item<double>() == doctest::Approx(1.0).epsilon(1e-6));
  // Whatever the inactive agent's data, nothing changes.
  in.returns = torch::tensor({2.0f, 100.0f}).view({1, 2});
  in.baseline = torch::tensor({1.0f, -50.0f}).view({1, 2});
  in.old_logp[0][1] = -30.0f;
  const Losses same = poca_loss(in, kWeights);
  CHECK(same.policy.item<double>() == l.policy.item<double>());
  CHECK(same.value.item<double>() == l.value.item<double>());
  CHECK(same.baseline.item<double>() == l.baseline.item<double>());
  CHECK(same.entropy.item<double>() == l.entropy.item<double>());
}
