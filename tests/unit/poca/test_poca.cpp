// MA-POCA on libtorch: the exported actor runs identically in Eigen, the
// critic's sets (who is in V, who is in each baseline), hand-computed
// advantages, learning a toy problem to near its optimum, exact resume, and
// runs started from another run or from an exported policy.
// libtorch first: its c10 logging header defines a CHECK macro (abort on
// failure) that would otherwise silently replace doctest's.
#include "tools/train/poca/trainer.h"
#undef CHECK
#include <doctest/doctest.h>

#include <filesystem>
#include <random>

#include "agents/policy/mlp.h"
#include "tests/unit/poca/toy_env.h"

using namespace pitwall;
using namespace pitwall::train;
using namespace pitwall::train::poca;

namespace {

TrainerOptions toy_options() {
  TrainerOptions o;
  o.poca.set_hidden(64);
  o.poca.set_layers(2);
  o.poca.set_critic_hidden(32);
  o.poca.set_batch_size(64);
  o.poca.set_learning_rate(3e-3);
  o.poca.set_init_log_std(-0.5);
  o.self_play.set_snapshot_every(0);
  o.seed = 11;
  o.max_steps = 200000;
  return o;
}

// An exported policy's layers (without its normaliser), for comparisons.
std::string layers(const proto::Policy& p) {
  std::string s;
  for (const auto& l : p.layers()) s += l.SerializeAsString();
  return s;
}

}  // namespace

TEST_CASE("the exported actor gives libtorch's outputs in Eigen (3 x 256 on 624 inputs, within 1e-5)") {
  torch::manual_seed(3);
  Actor actor(624, 256, 3, -0.5, 1.0);
  Normalizer norm(624, 5.0);
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.5f, 2.0f);
  std::vector<float> data(624 * 200);
  for (auto& v : data) v = g(rng);
  norm.update(data.data(), 200);
  proto::Policy p;
  export_actor(actor, norm, p);
  CHECK(p.layers_size() == 4);
  Mlp mlp = Mlp::from_proto(p);
  REQUIRE(mlp.inputs() == 624);
  REQUIRE(mlp.outputs() == 4);
  double worst = 0.0;
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXf x(624);
    for (int j = 0; j < 624; ++j) x[j] = 3.0f * g(rng);  // some beyond the clip
    torch::NoGradGuard guard;
    auto y = actor->forward(norm.apply(torch::from_blob(x.data(), {1, 624}).clone())).contiguous();
    const Eigen::VectorXf& e = mlp.forward(x);
    for (int j = 0; j < 4; ++j) worst = std::max(worst, static_cast<double>(std::abs(e[j] - y[0][j].item<float>())));
  }
  CHECK(worst < 1e-5);
}

TEST_CASE("the critic's sets: V ignores inactive agents, a baseline ignores the agent's own action") {
  torch::manual_seed(1);
  Critic critic(4, 16);
  torch::NoGradGuard guard;
  auto obs = torch::randn({1, 2, 4});
  auto acts = action_features(torch::tensor({{0.3f, -0.7f}}), torch::tensor({{2, 0}}, torch::kInt64));
  auto both = torch::ones({1, 2});
  auto only0 = torch::tensor({{1.0f, 0.0f}});
  // V over agent 0 alone does not change with the inactive agent's observation.
  auto obs2 = obs.clone();
  obs2[0][1] = torch::randn({4});
  CHECK(critic->value(obs, only0).item<float>() == critic->value(obs2, only0).item<float>());
  CHECK(critic->value(obs, both).item<float>() != critic->value(obs2, both).item<float>());
  // Agent 0's baseline: the same for any action of agent 0, not for agent 1's.
  auto own = acts.clone();
  own[0][0] = action_features(torch::tensor({-1.0f}), torch::tensor({1}, torch::kInt64))[0];
  auto other = acts.clone();
  other[0][1] = action_features(torch::tensor({1.0f}), torch::tensor({2}, torch::kInt64))[0];
  const float b0 = critic->baseline(obs, acts, both)[0][0].item<float>();
  CHECK(critic->baseline(obs, own, both)[0][0].item<float>() == b0);
  CHECK(critic->baseline(obs, other, both)[0][0].item<float>() != b0);
  // Once agent 1 has left the group, its action no longer matters to agent 0.
  CHECK(critic->baseline(obs, other, only0)[0][0].item<float>() ==
        critic->baseline(obs, acts, only0)[0][0].item<float>());
}

TEST_CASE("advantages by hand: 2 agents, 3 steps, one finishing early, a critic that always says 2") {
  torch::manual_seed(1);
  Critic critic(4, 8);
  {
    torch::NoGradGuard guard;
    auto* last = critic->head->children().back()->as<torch::nn::LinearImpl>();
    last->weight.zero_();
    last->bias.fill_(2.0);
  }
  // T = 3, E = 1, G = 2; rewards A: 1, 2, 3; B: 4, 5 then B is done.
  const std::vector<uint8_t> active{1, 1, 1, 1, 1, 0};
  const std::vector<float> reward{1, 4, 2, 5, 3, 0};
  std::vector<float> mask(active.begin(), active.end());
  auto m = torch::from_blob(mask.data(), {3, 2}).clone();
  const Estimates est = estimate(*critic, torch::randn({3, 2, 4}), torch::zeros({3, 2, kActionFeatures}), m, active,
                                 reward, 3, 1, 0.9, 0.5);
  for (double v : est.value) CHECK(v == doctest::Approx(2.0));
  // A: G2 = 3; G1 = 2 + 0.9 (0.5 * 2 + 0.5 * 3) = 4.25; G0 = 1 + 0.9 (0.5 * 2 + 0.5 * 4.25) = 3.8125
  // B: G1 = 5 + 0.9 * 2 = 6.8 (bootstrapped from A's group value); G0 = 4 + 0.9 (0.5 * 2 + 0.5 * 6.8) = 7.96
  const std::vector<float> returns{3.8125f, 7.96f, 4.25f, 6.8f, 3.0f, 0.0f};
  for (size_t k = 0; k < returns.size(); ++k) {
    CHECK(est.returns[k] == doctest::Approx(returns[k]));
    CHECK(est.advantages[k] == doctest::Approx(active[k] ? returns[k] - 2.0 : 0.0));
  }
}

TEST_CASE("on the toy problem the return rises to near its optimum within 60 iterations") {
  test::ToyEnv env(16);
  Trainer trainer(env, toy_options());
  double first = trainer.iterate().mean_return(), last = 0.0;
  for (int it = 1; it < 60; ++it) last = trainer.iterate().mean_return();
  MESSAGE("toy return: first ", first, ", after 60 iterations ", last, " (optimum ", test::ToyEnv::kOptimum, ")");
  CHECK(first < 0.75 * test::ToyEnv::kOptimum);
  CHECK(last > 0.9 * test::ToyEnv::kOptimum);
}

TEST_CASE("resuming from a checkpoint continues bit for bit") {
  const auto dir = std::filesystem::temp_directory_path() / ("pitwall-poca-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string ckpt = (dir / "checkpoint.pt").string();
  auto opt = toy_options();
  opt.self_play.set_snapshot_every(2);  // the snapshot pool is part of the state
  std::vector<float> straight, resumed;
  std::vector<double> straight_returns, resumed_returns;
  {
    test::ToyEnv env(8);
    Trainer t(env, opt);
    for (int i = 0; i < 3; ++i) t.iterate();
    t.save(ckpt);
    for (int i = 0; i < 3; ++i) straight_returns.push_back(t.iterate().mean_return());
    straight = t.state_vector();
  }
  {
    test::ToyEnv env(8);
    Trainer t(env, opt);
    t.load(ckpt);
    CHECK(t.iteration() == 3);
    for (int i = 0; i < 3; ++i) resumed_returns.push_back(t.iterate().mean_return());
    resumed = t.state_vector();
  }
  std::filesystem::remove_all(dir);
  CHECK(straight_returns == resumed_returns);
  REQUIRE(straight.size() == resumed.size());
  CHECK(straight == resumed);  // every parameter, bit for bit
}

TEST_CASE("--init-from: a new run takes an earlier run's networks, not its counters or optimiser") {
  const auto dir = std::filesystem::temp_directory_path() / ("pitwall-poca-init-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string ckpt = (dir / "checkpoint.pt").string();
  auto opt = toy_options();
  test::ToyEnv env(8);
  Trainer first(env, opt);
  for (int i = 0; i < 40; ++i) first.iterate();
  first.save(ckpt);
  opt.seed = opt.seed + 1;
  Trainer fresh(env, opt), second(env, opt);
  second.load_weights(ckpt);
  std::filesystem::remove_all(dir);
  CHECK(second.iteration() == 0);
  CHECK(second.steps() == 0);
  // Networks and normaliser are the first run's: the same exported actor, bit for bit.
  const proto::Policy a = first.export_policy(), b = second.export_policy(), c = fresh.export_policy();
  CHECK(a.SerializeAsString() == b.SerializeAsString());
  CHECK(a.SerializeAsString() != c.SerializeAsString());
  CHECK(first.state_vector() == second.state_vector());
  // It trains on from there: where a fresh run starts far below the optimum,
  // this one starts near it.
  const double from_scratch = fresh.iterate().mean_return(), initialised = second.iterate().mean_return();
  MESSAGE("first iteration's return: fresh ", from_scratch, ", initialised ", initialised, " (optimum ",
          test::ToyEnv::kOptimum, ")");
  CHECK(from_scratch < 0.75 * test::ToyEnv::kOptimum);
  CHECK(initialised > 0.85 * test::ToyEnv::kOptimum);
}

TEST_CASE("--init-from a policy file: its actor and normaliser, a new critic trained alone for critic_warmup") {
  auto opt = toy_options();
  test::ToyEnv env(8);
  Trainer first(env, opt);
  for (int i = 0; i < 40; ++i) first.iterate();
  const proto::Policy exported = first.export_policy();
  opt.seed = opt.seed + 1;
  opt.poca.set_critic_warmup(3);
  Trainer second(env, opt);
  second.load_policy(exported, 1e6);
  CHECK(second.iteration() == 0);
  // The actor and normaliser are the policy's, bit for bit; the critic is not the first run's.
  CHECK(second.export_policy().SerializeAsString() == exported.SerializeAsString());
  CHECK(second.state_vector() != first.state_vector());
  // The first critic_warmup iterations leave the actor as it is (the
  // normaliser, learnt from 1e6 rows, hardly moves); the next one trains it.
  double initialised = 0.0;
  for (int i = 0; i < 3; ++i) initialised = second.iterate().mean_return();
  CHECK(layers(second.export_policy()) == layers(exported));
  second.iterate();
  CHECK(layers(second.export_policy()) != layers(exported));
  MESSAGE("return while the critic warms up: ", initialised, " (optimum ", test::ToyEnv::kOptimum, ")");
  CHECK(initialised > 0.85 * test::ToyEnv::kOptimum);
}

TEST_CASE("--init-from a policy file of another shape is refused, naming the layer, and changes nothing") {
  auto opt = toy_options();
  test::ToyEnv env(8);
  Trainer trainer(env, opt);
  const std::string before = trainer.export_policy().SerializeAsString();
  opt.seed = opt.seed + 5;  // other weights, so that a half-done load would show
  const proto::Policy theirs = Trainer(env, opt).export_policy();
  REQUIRE(theirs.SerializeAsString() != before);
  proto::Policy other = theirs;
  other.mutable_layers(1)->set_outputs(other.layers(1).outputs() + 1);
  CHECK_THROWS_WITH_AS(trainer.load_policy(other, 1e6), doctest::Contains("layer 1"), std::invalid_argument);
  proto::Policy fewer = theirs;
  fewer.mutable_layers()->RemoveLast();
  CHECK_THROWS_AS(trainer.load_policy(fewer, 1e6), std::invalid_argument);
  proto::Policy narrow = theirs;
  narrow.mutable_input_normalizer()->mutable_mean()->RemoveLast();
  CHECK_THROWS_WITH_AS(trainer.load_policy(narrow, 1e6), doctest::Contains("normaliser"), std::invalid_argument);
  CHECK(trainer.export_policy().SerializeAsString() == before);  // nothing was half loaded
}

TEST_CASE("a run from a policy file resumed within the critic's warm-up keeps warming up") {
  const auto dir = std::filesystem::temp_directory_path() / ("pitwall-poca-warm-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string ckpt = (dir / "checkpoint.pt").string();
  auto opt = toy_options();
  opt.poca.set_critic_warmup(3);
  test::ToyEnv env(8);
  Trainer first(env, opt);
  const proto::Policy exported = first.export_policy();
  Trainer run(env, opt);
  run.load_policy(exported, 1e6);
  run.iterate();
  run.save(ckpt);
  Trainer resumed(env, opt);
  resumed.load(ckpt);
  std::filesystem::remove_all(dir);
  for (int i = 0; i < 2; ++i) resumed.iterate();  // the warm-up's second and third iterations
  CHECK(layers(resumed.export_policy()) == layers(exported));
  resumed.iterate();
  CHECK(layers(resumed.export_policy()) != layers(exported));
}
