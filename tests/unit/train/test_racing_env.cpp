// The training environment: deterministic per seed, observed exactly as the
// agents observe, rewards that follow the race, absorbing and retired karts.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "agents/policy/driver.h"
#include "common/config.h"
#include "common/textproto.h"
#include "tools/train/racing_env.h"

using namespace pitwall;
using namespace pitwall::train;

namespace {

proto::TrainConfig config(proto::TrainConfig::Targets targets, int envs = 2) {
  proto::TrainConfig c;
  c.set_targets(targets);
  c.add_tracks("tracks/oval.track");
  c.add_tracks("tracks/oval-large-cw.track");
  c.set_envs(static_cast<uint32_t>(envs));
  c.set_time_limit_s(40);
  return c;
}

const std::vector<TrainingTrack>& tracks() {
  static const auto t = load_training_tracks(config(proto::TrainConfig::TARGETS_PLAN), PITWALL_SOURCE_DIR);
  return t;
}

std::vector<AgentAction> all(const VecEnv& env, bool learners, AgentAction a) {
  return std::vector<AgentAction>(static_cast<size_t>(env.envs() * (learners ? env.learners() : env.opponents())), a);
}

// One episode in every env of `c` from seed `seed`, every learner and every
// opponent acting alike: the summed learner reward; `stats` its statistics.
double episode_reward(const proto::TrainConfig& c, uint64_t seed, AgentAction learner, AgentAction opponent,
                      EpisodeStats& stats) {
  RacingEnv env(c, tracks());
  env.reset(seed);
  double total = 0.0;
  while (!env.all_over()) {
    env.step(all(env, true, learner), all(env, false, opponent));
    for (float r : env.reward) total += r;
  }
  stats = env.stats();
  return total;
}

}  // namespace

TEST_CASE("the same seed gives the same episodes, whatever the thread count") {
  auto c1 = config(proto::TrainConfig::TARGETS_PLAN, 3);
  c1.set_threads(1);
  auto c2 = c1;
  c2.set_threads(2);
  RacingEnv a(c1, tracks()), b(c2, tracks());
  a.reset(42);
  b.reset(42);
  CHECK(a.obs == b.obs);
  for (int k = 0; k < 50; ++k) {
    const AgentAction act{static_cast<float>(std::sin(k * 0.3)), k % 3};
    a.step(all(a, true, act), all(a, false, act));
    b.step(all(b, true, act), all(b, false, act));
  }
  CHECK(a.obs == b.obs);
  CHECK(a.reward == b.reward);
  RacingEnv c(c1, tracks());
  c.reset(43);
  CHECK(c.obs != a.obs);
}

TEST_CASE("learners see exactly what an agent's observer sees") {
  RacingEnv env(config(proto::TrainConfig::TARGETS_RACING_LINE, 1), tracks());
  env.reset(7);
  const auto& sim = env.race(0);
  const auto& state = env.state(0);
  const auto spec = driver_spec(config(proto::TrainConfig::TARGETS_RACING_LINE));
  const TrainingTrack* tt = nullptr;
  for (const auto& t : tracks())
    if (&t.track == &sim.track()) tt = &t;
  REQUIRE(tt != nullptr);
  // The racing agents' target source (agents/parts/targets.h), as fixed-rl builds it.
  const TargetSource source(TargetKind::RacingLine, sim.track(), &tt->line, sim.config().physics().top_speed());
  for (int i = 0; i < 2; ++i) {
    policy::Observer obs(spec);
    const auto& x =
        obs.push(sim.track(), sim.config(), state, i, source.ahead(state.karts(i), nullptr, spec.observation.targets));
    REQUIRE(x.size() == env.obs_size());
    const float* got = &env.obs[static_cast<size_t>(i) * static_cast<size_t>(env.obs_size())];
    CHECK(std::equal(x.data(), x.data() + x.size(), got));
  }
  CHECK(env.critic_obs_size() == 78);
  CHECK(env.obs_size() == 78 * 8);
}

TEST_CASE("full throttle down the straight earns speed and checkpoint rewards") {
  RacingEnv env(config(proto::TrainConfig::TARGETS_CENTRES, 1), tracks());
  env.reset(3);
  double total = 0.0, best = 0.0;
  for (int k = 0; k < 80 && !env.all_over(); ++k) {  // 3.2 s: past the next checkpoint (10 m)
    env.step(all(env, true, {0.0f, 2}), all(env, false, {0.0f, 2}));
    total += env.reward[0];
    best = std::max(best, static_cast<double>(env.reward[0]));
  }
  CHECK(env.state(0).karts(0).passed() >= 1);
  CHECK(env.state(0).karts(0).speed() > 5.0);
  CHECK(best > 5.0);  // a checkpoint step: base (>= 0.4 * 5) + time (~10 * 0.97)
  CHECK(total > 10.0);
}

TEST_CASE("karts that never move retire after stuck_after_s and the episode ends") {
  auto c = config(proto::TrainConfig::TARGETS_PLAN, 2);
  c.set_stuck_after_s(2.0);
  RacingEnv env(c, tracks());
  env.reset(5);
  int steps = 0;
  while (!env.all_over() && steps < 1000) {
    env.step(all(env, true, {0.0f, 0}), all(env, false, {0.0f, 0}));
    ++steps;
  }
  // 2 s at 4 ticks of 0.01 s per decision: 50 decisions, and one more to notice.
  CHECK(steps >= 50);
  CHECK(steps <= 52);
  CHECK(std::all_of(env.active.begin(), env.active.end(), [](uint8_t a) { return a == 0; }));
  const EpisodeStats s = env.stats();
  CHECK(s.episodes == 4);
  CHECK(s.finished == 0);
  CHECK(s.length_sum == doctest::Approx(4.0 * steps));
}

TEST_CASE("traffic: the opposing team is two lane followers on the front row, whatever the opponent actions say") {
  auto c = config(proto::TrainConfig::TARGETS_PLAN, 2);
  c.set_stuck_after_s(30.0);
  c.mutable_traffic()->set_ratio(1.0);
  c.mutable_traffic()->set_min_speed(6.0);
  c.mutable_traffic()->set_max_speed(8.0);
  RacingEnv env(c, tracks());
  env.reset(11);
  for (int e = 0; e < env.envs(); ++e) {
    const auto& karts = env.race(e).config().karts();
    for (int i = 0; i < 4; ++i) CHECK((karts[i].grid_slot() >= 2) == (i < 2));  // learners behind
    CHECK(karts[2].controller() == "lane-follower");
    CHECK(karts[3].controller() == "lane-follower");
  }
  // Learners brake; the "opponent policy" asks for full reverse, hard left.
  for (int k = 0; k < 150 && !env.all_over(); ++k) env.step(all(env, true, {0.0f, 0}), all(env, false, {1.0f, 0}));
  for (int e = 0; e < env.envs(); ++e) {
    const auto& track = env.race(e).track();
    for (int i = 2; i < 4; ++i) {
      const auto& ks = env.state(e).karts(i);
      const auto& params = env.race(e).config().karts(i).params();
      CAPTURE(e);
      CAPTURE(i);
      CHECK(ks.passed() >= 2);  // 6 s at up to 8 m/s, 10 m between checkpoints
      CHECK(ks.speed() > 3.0);
      CHECK(ks.speed() <= std::stod(params.at("max_speed")) + 0.3);
      CHECK(std::abs(ks.offset() - track.lane_offset(std::stoi(params.at("lane")))) < 0.6);
    }
    CHECK(env.state(e).karts(0).passed() == 0);
    CHECK(env.state(e).karts(1).passed() == 0);
  }
}

TEST_CASE("a collision the referee charges to a learner costs collision_at_fault") {
  // Learners at full throttle into traffic that crawls on random lanes: some
  // of them run into its back. Same seed and actions with and without the
  // penalty: the rewards differ by exactly the penalty per charged collision.
  auto c = config(proto::TrainConfig::TARGETS_CENTRES, 8);
  c.set_stuck_after_s(30.0);
  c.set_time_limit_s(8.0);
  c.mutable_traffic()->set_ratio(1.0);
  c.mutable_traffic()->set_min_speed(0.5);
  c.mutable_traffic()->set_max_speed(1.0);
  auto run = [&](double penalty, EpisodeStats& stats) {
    auto cc = c;
    cc.mutable_rewards()->set_collision_at_fault(penalty);
    return episode_reward(cc, 4, {0.0f, 2}, {0.0f, 2}, stats);
  };
  EpisodeStats without, with;
  const double a = run(0.0, without), b = run(10.0, with);
  CHECK(with.collisions > 0);
  CHECK(with.collisions == without.collisions);
  CHECK(b - a == doctest::Approx(-10.0 * with.collisions).epsilon(1e-4));
}

TEST_CASE("a wall contact the referee charges to a learner costs track_limit") {
  // Learners at full throttle with the wheel turned hard left run into the
  // wall, and some stay on it. Same seed and actions with and without the
  // penalty: the rewards differ by exactly the penalty per charged contact.
  auto c = config(proto::TrainConfig::TARGETS_CENTRES, 4);
  c.set_stuck_after_s(30.0);
  c.set_time_limit_s(8.0);
  auto run = [&](double penalty, EpisodeStats& stats) {
    auto cc = c;
    cc.mutable_rewards()->set_track_limit(penalty);
    return episode_reward(cc, 5, {1.0f, 2}, {0.0f, 1}, stats);
  };
  EpisodeStats without, with;
  const double a = run(0.0, without), b = run(3.0, with);
  CHECK(with.track_limits >= with.episodes);  // every learner touched a wall
  CHECK(with.track_limits == without.track_limits);
  CHECK(b - a == doctest::Approx(-3.0 * with.track_limits).epsilon(1e-4));
}

TEST_CASE("the committed policies carry the driver spec their training config trains") {
  const std::vector<std::pair<std::string, TargetKind>> policies = {
      {"mcts-rl", TargetKind::Plan}, {"fixed-rl", TargetKind::RacingLine}, {"e2e", TargetKind::Checkpoints}};
  for (const auto& entry : policies) {
    const std::string& name = entry.first;  // not a binding: CAPTURE's lambda captures it (clang < 16)
    const TargetKind kind = entry.second;
    CAPTURE(name);
    proto::Policy p;
    REQUIRE(p.ParseFromString(read_file(std::string(PITWALL_SOURCE_DIR) + "/policies/" + name + ".policy")));
    REQUIRE(p.has_driver());
    const policy::DriverSpec spec = policy::driver_spec(p);
    CHECK(spec.targets == kind);
    CHECK(spec.observation.targets == 5);
    CHECK(spec.observation.karts == 4);
    CHECK(spec.inputs() == static_cast<int>(p.layers(0).inputs()));
    proto::Policy again = p;
    again.clear_driver();
    add_driver_spec(again);  // from the provenance's training config
    CHECK(again.driver().SerializeAsString() == p.driver().SerializeAsString());
  }
  proto::Policy bare;
  CHECK_THROWS_AS(policy::driver_spec(bare), std::runtime_error);
}

TEST_CASE("generated training tracks: added to the files, held-out seeds refused") {
  proto::TrainConfig c = config(proto::TrainConfig::TARGETS_RACING_LINE);
  c.mutable_generated_tracks()->set_first_seed(5);
  c.mutable_generated_tracks()->set_count(2);
  const auto t = load_training_tracks(c, PITWALL_SOURCE_DIR);
  REQUIRE(t.size() == 4);
  CHECK(t[2].path == "generated:5");
  CHECK(t[2].track.name() == "gen-5");
  CHECK(t[3].track.name() == "gen-6");
  CHECK(t[2].line.size() > 0);
  CHECK(t[2].track.length() >= 400.0);
  CHECK(t[2].track.length() <= 900.0);
  // A race steps on a generated track: its envs draw from all four.
  RacingEnv env(c, t);
  env.reset(1);
  c.mutable_generated_tracks()->set_first_seed(9000);  // 9000 and 9001: the second is held out
  CHECK_THROWS_AS(load_training_tracks(c, PITWALL_SOURCE_DIR), pitwall::ConfigError);
}

TEST_CASE("generated training tracks: listed seeds beside the range, held-out ones refused") {
  proto::TrainConfig c = config(proto::TrainConfig::TARGETS_RACING_LINE);
  c.mutable_generated_tracks()->set_first_seed(5);
  c.mutable_generated_tracks()->set_count(1);
  c.mutable_generated_tracks()->add_seeds(40);
  const auto t = load_training_tracks(c, PITWALL_SOURCE_DIR);
  REQUIRE(t.size() == 4);
  CHECK(t[2].track.name() == "gen-5");
  CHECK(t[3].path == "generated:40");
  CHECK(t[3].track.name() == "gen-40");
  c.mutable_generated_tracks()->set_count(0);
  c.clear_tracks();
  CHECK(load_training_tracks(c, PITWALL_SOURCE_DIR).size() == 1);  // listed seeds alone are enough
  c.mutable_generated_tracks()->add_seeds(9001);
  CHECK_THROWS_AS(load_training_tracks(c, PITWALL_SOURCE_DIR), pitwall::ConfigError);
}

TEST_CASE("random tactical plans: a share of the new lateral choices on the racing line, as the planner offers it") {
  const auto waypoints = [](double share, uint64_t seed) {
    auto c = config(proto::TrainConfig::TARGETS_PLAN, 1);
    c.set_plan_racing_line(share);
    RacingEnv env(c, tracks());
    env.reset(seed);
    const TrainingTrack* tt = nullptr;
    for (const auto& t : tracks())
      if (&t.track == &env.race(0).track()) tt = &t;
    REQUIRE(tt != nullptr);
    int on_line = 0, total = 0;
    for (const proto::Plan& plan : env.plans(0))
      for (const proto::Waypoint& w : plan.waypoints()) {
        ++total;
        if (!w.racing_line()) continue;
        ++on_line;
        // The line's offset at the waypoint's checkpoint, its lane, capped at the line's speed.
        const double s = tt->track.checkpoint(static_cast<int>(w.checkpoint())).s;
        CHECK(w.offset() == tt->line.offset_at(s));
        CHECK(static_cast<int>(w.lane()) == tt->track.lane_at(w.offset()));
        CHECK(w.speed() <= tt->line.speed_at(s));
      }
    return std::pair{on_line, total};
  };
  const auto none = waypoints(0.0, 5);
  CHECK(none.first == 0);
  // Each kart starts on its own lane; after its first new choice every
  // waypoint is on the line when the share is 1, and about half with 0.5.
  const auto all_line = waypoints(1.0, 5);
  CHECK(all_line.first > all_line.second * 8 / 10);
  const auto half = waypoints(0.5, 5);
  CHECK(half.first > half.second / 4);
  CHECK(half.first < half.second * 3 / 4);
  auto bad = config(proto::TrainConfig::TARGETS_PLAN, 1);
  bad.set_plan_racing_line(1.5);
  CHECK_THROWS_AS(RacingEnv(bad, tracks()), ConfigError);
}
