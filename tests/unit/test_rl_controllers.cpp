// The MARL controllers (agents/controllers/rl.cpp): they refuse policies
// that do not fit, hold their command between decisions, and the committed
// policies drive headless races (RaceSim through the agent's ControlLoop).
#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <numbers>
#include <fstream>
#include <map>
#include <memory>

#include "agents/control_loop.h"
#include "agents/controller.h"
#include "agents/policy/driver.h"
#include "common/config.h"
#include "proto/policy.pb.h"
#include "server/race_sim.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

namespace {

std::string source(const std::string& rel) { return std::string(PITWALL_SOURCE_DIR) + "/" + rel; }

proto::RaceConfig race(const std::string& controller, const std::string& policy, int karts = 1) {
  proto::RaceConfig c;
  c.set_track(source("tracks/complex.track"));
  c.set_laps(1);
  c.set_time_limit_s(60);
  c.set_mode(proto::MODE_LOCKSTEP);
  for (int i = 0; i < karts; ++i) {
    auto* k = c.add_karts();
    k->set_id(static_cast<uint32_t>(i + 1));
    k->set_team(static_cast<uint32_t>(i % 2 + 1));
    k->set_controller(controller);
    if (!policy.empty()) (*k->mutable_params())["policy"] = policy;
  }
  return c;
}

// The driver spec the committed policies carry, for `targets`.
void set_driver(proto::Policy& p, proto::DriverSpec::Targets targets) {
  p.mutable_driver()->set_targets(targets);
  p.mutable_driver()->set_target_count(5);
  p.mutable_driver()->set_karts(4);
  p.mutable_driver()->set_frames(8);
  p.mutable_driver()->set_decision_ticks(4);
  p.mutable_driver()->set_range(20.0);
}

// A one-layer policy of the right shape: steer = input 0 (own speed / v_max),
// pedal logits favour throttle; trained "for" `targets`.
std::string write_policy(const std::string& name, proto::DriverSpec::Targets targets, int inputs) {
  proto::Policy p;
  p.set_name(name);
  auto* l = p.add_layers();
  l->set_inputs(static_cast<uint32_t>(inputs));
  l->set_outputs(4);
  for (int o = 0; o < 4; ++o)
    for (int i = 0; i < inputs; ++i) l->add_weights(o == 0 && i == 0 ? 1.0f : 0.0f);
  for (float b : {0.0f, 0.0f, 0.0f, 1.0f}) l->add_bias(b);
  set_driver(p, targets);
  const auto path = test::scratch_dir("pitwall-test-rl-controllers") / (name + ".policy");
  std::ofstream(path, std::ios::binary) << p.SerializeAsString();
  return path.string();
}

// One e2e kart standing on the complex track's grid with the write_policy
// policy (full throttle, steer = own speed / v_max), its controller, and the
// state message to edit; at(t) asks the controller at race time t.
struct StandingKart {
  explicit StandingKart(const std::string& name, const std::map<std::string, std::string>& params = {})
      : track(Track::load(source("tracks/complex.track"))),
        path(write_policy(name, proto::DriverSpec::TARGETS_CENTRES, 624)),
        config(race("e2e", path)) {
    for (const auto& [k, v] : params) (*config.mutable_karts(0)->mutable_params())[k] = v;
    ctl = make_controller(track, config, 0);  // keeps references to track and config
    sim::RaceSim sim(track, config);
    sim.fill_state(state);  // standing still, facing along the start straight (east)
  }
  StandingKart(const StandingKart&) = delete;
  StandingKart& operator=(const StandingKart&) = delete;
  ~StandingKart() { std::filesystem::remove(path); }
  Controls at(double t) {
    state.set_time(t);
    state.set_tick(static_cast<uint64_t>(t * 100.0));
    return ctl.tracker->control(state, nullptr);
  }
  Track track;
  std::string path;
  proto::RaceConfig config;
  Controller ctl;
  proto::WorldState state;
};

}  // namespace

TEST_CASE("a policy trained for other targets, of the wrong shape, or missing is refused with the reason") {
  const Track track = Track::load(source("tracks/complex.track"));
  const std::string centres = write_policy("centres", proto::DriverSpec::TARGETS_CENTRES, 624);
  auto c = race("fixed-rl", centres);
  CHECK_THROWS_WITH_AS(make_controller(track, c, 0), doctest::Contains("trained with checkpoints targets"),
                       ConfigError);
  const std::string small = write_policy("small", proto::DriverSpec::TARGETS_CENTRES, 78);
  c = race("e2e", small);
  CHECK_THROWS_WITH_AS(make_controller(track, c, 0), doctest::Contains("78 inputs"), ConfigError);
  c = race("e2e", "/nonexistent/e2e.policy");
  CHECK_THROWS_WITH_AS(make_controller(track, c, 0), doctest::Contains("/nonexistent/e2e.policy"), ConfigError);
  c = race("e2e", centres, 5);
  CHECK_THROWS_WITH_AS(make_controller(track, c, 0), doctest::Contains("at most 4 karts"), ConfigError);
  c = race("e2e", centres);
  CHECK_NOTHROW(make_controller(track, c, 0));
  std::filesystem::remove(centres);
  std::filesystem::remove(small);
}

TEST_CASE("the command is decided every decision_ticks ticks and held in between") {
  const Track track = Track::load(source("tracks/complex.track"));
  const std::string path = write_policy("hold", proto::DriverSpec::TARGETS_CENTRES, 624);
  const auto c = race("e2e", path);
  Controller ctl = make_controller(track, c, 0);
  sim::RaceSim sim(track, c);
  proto::WorldState s;
  sim.fill_state(s);
  const Controls first = ctl.tracker->control(s, nullptr);
  CHECK(first.throttle == 1.0);                // the throttle logit wins
  CHECK(first.steer == doctest::Approx(0.0));  // standing still: steer = speed / v_max = 0
  sim.set_control(0, {1.0, 0.0});
  for (int t = 0; t < 2; ++t) sim.step();
  sim.fill_state(s);  // tick 2: still the first decision's command
  CHECK(ctl.tracker->control(s, nullptr).steer == first.steer);
  for (int t = 0; t < 2; ++t) sim.step();
  sim.fill_state(s);  // tick 4: a new decision, now moving
  REQUIRE(s.karts(0).speed() > 0.0);
  CHECK(ctl.tracker->control(s, nullptr).steer == doctest::Approx(s.karts(0).speed() / 15.0).epsilon(1e-4));
  std::filesystem::remove(path);
}

TEST_CASE("a kart stuck for stuck_s backs out for recover_s, rejoins for rejoin_s, then the policy drives again") {
  StandingKart kart("stuck");
  auto at = [&](double t) { return kart.at(t); };
  // Against the left wall: 4 m left of the centre line (+y on the straight).
  auto* k = kart.state.mutable_karts(0);
  k->set_y(4.0);
  k->set_offset(4.0);
  CHECK(at(0.0).throttle == 1.0);
  CHECK(at(0.98).throttle == 1.0);  // slow for less than 1 s: still the policy
  const Controls back = at(1.02);   // slow for 1 s: reverse
  CHECK(back.throttle == -1.0);
  CHECK(std::abs(back.steer) == 1.0);
  CHECK(at(1.9).throttle == -1.0);  // for recover_s = 1 s
  // Rejoin: the lane follower on a middle lane (1.25 m from the centre line)
  // drives off, steering right, away from the wall; the policy would not steer.
  const Controls rejoin = at(2.1);
  CHECK(rejoin.throttle == 1.0);
  CHECK(rejoin.steer < -0.3);
  CHECK(at(3.9).steer < -0.3);      // for rejoin_s = 2 s
  const Controls policy = at(4.1);  // then the policy again, with a fresh stuck timer
  CHECK(policy.throttle == 1.0);
  CHECK(policy.steer == doctest::Approx(0.0));
  CHECK(at(5.0).steer == doctest::Approx(0.0));
  CHECK(at(5.1).throttle == -1.0);  // 1 s after the recovery ended: stuck again
  // Backing out stops adding speed beyond 3 m/s.
  k->set_speed(-3.5);
  CHECK(at(5.5).throttle == 0.0);
  k->set_speed(-2.0);
  CHECK(at(5.6).throttle == -1.0);
}

TEST_CASE("a stuck kart facing backwards skips backing out and rejoins at once") {
  StandingKart kart("stuck-backwards");
  auto at = [&](double t) { return kart.at(t); };
  auto* k = kart.state.mutable_karts(0);
  k->set_heading(std::numbers::pi - 0.3);  // facing west, nose a little to the north
  CHECK(at(0.0).throttle == 1.0);
  const Controls turn = at(1.02);  // stuck: forward, turning round at full lock (right, through north)
  CHECK(turn.throttle > 0.0);
  CHECK(turn.steer == -1.0);
  k->set_heading(-std::numbers::pi + 0.3);  // west, nose a little to the south
  CHECK(at(2.0).steer == 1.0);              // turns left, through south
  k->set_heading(0.5);                      // round: the lane follower drives on
  CHECK(at(2.9).throttle == 1.0);
  CHECK(at(2.9).steer < 0.0);                    // back right, towards its lane
  CHECK(at(3.1).steer == doctest::Approx(0.0));  // the policy after rejoin_s = 2 s
}

TEST_CASE("a kart whose turn-round got nowhere backs out before turning round again") {
  StandingKart kart("stuck-nose-at-wall");
  auto at = [&](double t) { return kart.at(t); };
  auto* k = kart.state.mutable_karts(0);
  k->set_heading(std::numbers::pi - 0.3);  // facing west, nose at a wall: it never moves
  auto turning = [](const Controls& c) { return c.throttle > 0.0 && c.steer == -1.0; };
  CHECK(turning(at(1.02)));  // stuck: turns round at once
  CHECK(turning(at(3.0)));   // for rejoin_s = 2 s
  // Stuck again 1 s after the recovery, where the turn-round began: back out.
  const Controls back = at(4.1);
  CHECK(back.throttle == -1.0);
  CHECK(back.steer == 1.0);                      // in reverse, a left steer turns the nose right, round to the east
  CHECK(at(5.0).throttle == -1.0);               // for recover_s = 1 s
  CHECK(turning(at(5.5)));                       // then the turn-round, from further out
  CHECK(at(7.2).steer == doctest::Approx(0.0));  // the policy after rejoin_s
  CHECK(turning(at(8.2)));                       // stuck after backing out: a turn-round again
  k->set_x(k->x() + 2.0);                        // which moved it 2 m
  CHECK(turning(at(11.3)));                      // so the next one turns round too
}

TEST_CASE("rejoin_s 0 keeps the recovery to backing out, facing backwards too") {
  StandingKart kart("stuck-norejoin", {{"rejoin_s", "0"}});
  auto at = [&](double t) { return kart.at(t); };
  CHECK(at(0.0).throttle == 1.0);
  CHECK(at(1.02).throttle == -1.0);
  CHECK(at(1.9).throttle == -1.0);
  CHECK(at(2.1).throttle == 1.0);  // the policy again
  CHECK(at(2.1).steer == doctest::Approx(0.0));
  kart.state.mutable_karts(0)->set_heading(std::numbers::pi);
  CHECK(at(3.2).throttle == -1.0);  // stuck again, facing backwards: backs out all the same
}

namespace {

// A one-layer policy whose steer is the 4th target's lateral position in the
// ego frame (input 44 + 3 x 5 + 1: after the own 8 and 3 x 12 kart values),
// trained "for" `targets`.
std::string write_lateral_policy(proto::DriverSpec::Targets targets) {
  proto::Policy p;
  p.set_name("lateral");
  auto* l = p.add_layers();
  l->set_inputs(624);
  l->set_outputs(4);
  for (int o = 0; o < 4; ++o)
    for (int i = 0; i < 624; ++i) l->add_weights(o == 0 && i == 60 ? 1.0f : 0.0f);
  for (float b : {0.0f, 0.0f, 0.0f, 1.0f}) l->add_bias(b);
  set_driver(p, targets);
  const auto path = (test::scratch_dir("pitwall-test-rl-controllers") / "lateral.policy").string();
  std::ofstream(path, std::ios::binary) << p.SerializeAsString();
  return path;
}

// The first steer of `controller` from the grid of the complex track, with
// min_lane_radius `radius` (nullptr: the default) and `plan`.
double first_steer(const std::string& controller, const std::string& policy, const char* radius,
                   const proto::Plan* plan) {
  const Track track = Track::load(source("tracks/complex.track"));
  auto c = race(controller, policy);
  if (radius != nullptr) (*c.mutable_karts(0)->mutable_params())["min_lane_radius"] = radius;
  Controller ctl = make_controller(track, c, 0);
  sim::RaceSim sim(track, c);
  proto::WorldState s;
  sim.fill_state(s);
  return ctl.tracker->control(s, plan).steer;
}

}  // namespace

TEST_CASE("fixed-rl's min_lane_radius moves a racing-line target in a tight corner outward, and is off by default") {
  // From the grid (offset 1.25 m) the 4th target is checkpoint 4, where the
  // first S-bend's right turn (centre radius 12 m) begins: straight ahead,
  // 40 m on. The racing line is at -0.20 m there, where the lane turns at
  // 11.8 m; made drivable, the target moves out to the lane at 1.25 m.
  const std::string path = write_lateral_policy(proto::DriverSpec::TARGETS_RACING_LINE);
  const double plain = first_steer("fixed-rl", path, nullptr, nullptr);
  const double off = first_steer("fixed-rl", path, "0", nullptr);
  const double drivable = first_steer("fixed-rl", path, "12", nullptr);
  MESSAGE("4th target y / 20 m: racing line ", plain, ", made drivable ", drivable);
  CHECK(plain == off);
  CHECK(plain == doctest::Approx((-0.20 - 1.25) / 20.0).epsilon(0.02));
  CHECK(drivable == doctest::Approx(0.0));  // moved left, outward of the right turn: dead ahead
  std::filesystem::remove(path);
}

TEST_CASE("mcts-rl moves a planned lane tighter than min_lane_radius (12 m) outward, and 0 drives it as planned") {
  // A plan keeping lane 1 (offset -1.25 m): at checkpoint 4, the right turn of
  // centre radius 12 m, that lane turns at 10.75 m. By default the target
  // moves out to the kart's own lane at 1.25 m (dead ahead); with
  // min_lane_radius 0 it stays on the plan's lane, as the training
  // environment hands it to the policy.
  const std::string path = write_lateral_policy(proto::DriverSpec::TARGETS_PLAN);
  proto::Plan plan;
  for (uint32_t passed = 1; passed <= 8; ++passed) {
    proto::Waypoint& w = *plan.add_waypoints();
    w.set_checkpoint(passed);
    w.set_passed(passed);
    w.set_lane(1);
    w.set_speed(10.0);
  }
  const double drivable = first_steer("mcts-rl", path, nullptr, &plan);
  const double planned = first_steer("mcts-rl", path, "0", &plan);
  MESSAGE("4th target y / 20 m: made drivable ", drivable, ", as planned ", planned);
  CHECK(drivable == doctest::Approx(0.0));
  CHECK(planned == doctest::Approx((-1.25 - 1.25) / 20.0).epsilon(0.02));
  std::filesystem::remove(path);
}

TEST_CASE("every policy controller wears the follow guard: it brakes behind a closing kart, time 0 lets it through") {
  // The write_policy policy asks for full throttle. Kart 1 is 4 m ahead of
  // kart 0 along the track in the same line (body gap 2 m) and 5 m/s slower:
  // the guard needs s1 0.3 + margin 0.3 + 5 x 1 s + 25 / 32 = 6.4 m, so the
  // throttle is held at -follow_guard_brake (0.5).
  const Track track = Track::load(source("tracks/complex.track"));
  const std::map<std::string, proto::DriverSpec::Targets> targets = {
      {"mcts-rl", proto::DriverSpec::TARGETS_PLAN},
      {"fixed-rl", proto::DriverSpec::TARGETS_RACING_LINE},
      {"e2e", proto::DriverSpec::TARGETS_CENTRES}};
  for (const auto& entry : targets) {
    const std::string& controller = entry.first;
    const proto::DriverSpec::Targets kind = entry.second;
    CAPTURE(controller);
    const std::string path = write_policy("guarded-" + controller, kind, 624);
    for (const char* time : {"1", "0"}) {
      auto c = race(controller, path, 2);
      (*c.mutable_karts(0)->mutable_params())["follow_guard_time"] = time;
      Controller ctl = make_controller(track, c, 0);
      sim::RaceSim sim(track, c);
      proto::WorldState s;
      sim.fill_state(s);
      for (int i = 0; i < 2; ++i) {
        s.mutable_karts(i)->set_s(100.0 + 4.0 * i);
        s.mutable_karts(i)->set_offset(0.0);
        s.mutable_karts(i)->set_speed(10.0 - 5.0 * i);
      }
      CHECK(ctl.tracker->control(s, nullptr).throttle == (std::string(time) == "1" ? -0.5 : 1.0));
    }
    std::filesystem::remove(path);
  }
}
