// mcts-stanley, the one-file example controller (agents/controllers/mcts_stanley.cpp):
// registered with its parts, and it drives laps headless (RaceSim, the
// planner called in-process on the lockstep schedule as agents/control_loop.h).
#include <doctest/doctest.h>

#include <cmath>
#include <optional>

#include "agents/controller.h"
#include "common/config.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

proto::Results drive(const Track& track, const proto::RaceConfig& config) {
  sim::RaceSim sim(track, config);
  std::vector<Controller> controllers;
  for (int i = 0; i < sim.num_karts(); ++i) controllers.push_back(make_controller(track, config, i));
  const auto period = static_cast<uint64_t>(std::lround(config.timing().physics_hz() / config.timing().planner_hz()));
  std::vector<std::optional<proto::Plan>> pending(controllers.size()), in_force(controllers.size());
  proto::WorldState state;
  while (!sim.over()) {
    sim.fill_state(state);
    for (size_t i = 0; i < controllers.size(); ++i) {
      auto& c = controllers[i];
      if (c.planner && state.tick() % period == 0) {
        in_force[i] = pending[i];
        pending[i] = c.planner->plan(state);
      }
      sim.set_control(static_cast<int>(i), c.tracker->control(state, in_force[i] ? &*in_force[i] : nullptr));
    }
    for (int t = 0; t < ticks_per_state(config) && !sim.over(); ++t) sim.step();
  }
  return sim.results();
}

proto::RaceConfig race(const std::string& track, int laps, const std::vector<std::string>& controllers) {
  proto::RaceConfig c;
  c.set_track(std::string(PITWALL_SOURCE_DIR) + "/tracks/" + track + ".track");
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(120);
  c.set_mode(proto::MODE_LOCKSTEP);
  c.mutable_timing()->set_planner_hz(2.0);
  for (size_t i = 0; i < controllers.size(); ++i) {
    auto* k = c.add_karts();
    k->set_id(static_cast<uint32_t>(i + 1));
    k->set_team(static_cast<uint32_t>(i % 2 + 1));
    k->set_controller(controllers[i]);
    if (controllers[i] == "mcts-stanley") (*k->mutable_params())["iterations"] = "2000";
  }
  return c;
}

const proto::KartResult& result_of(const proto::Results& r, uint32_t kart) {
  for (const auto& k : r.karts())
    if (k.kart() == kart) return k;
  FAIL("no result for kart " << kart);
  return r.karts(0);
}

}  // namespace

TEST_CASE("mcts-stanley is registered with its parts and their parameters") {
  const ControllerSpec& spec = Registry::instance().spec("mcts-stanley");
  REQUIRE(spec.parts.size() == 3);
  CHECK(spec.parts[0]->name == "mcts");
  CHECK(spec.parts[1]->name == "stanley");
  CHECK(spec.parts[2]->name == "recovery");
  const std::string listed = Registry::instance().describe();
  CHECK(listed.find("mcts-stanley: ") != std::string::npos);
  CHECK(listed.find("tracker stanley: ") != std::string::npos);
  // A key of another controller's tracker is not one of its parts' keys.
  auto c = race("oval", 1, {"mcts-stanley"});
  (*c.mutable_karts(0)->mutable_params())["blend_fraction"] = "0.5";
  const Track oval = Track::load(c.track());
  CHECK_THROWS_WITH_AS(make_controller(oval, c, 0), doctest::Contains("unknown parameter(s): blend_fraction"),
                       ConfigError);
}

TEST_CASE("mcts-stanley drives two laps of the oval cleanly, alone") {
  const auto c = race("oval", 2, {"mcts-stanley"});
  const Track track = Track::load(c.track());
  const proto::Results r = drive(track, c);
  const auto& k = result_of(r, 1);
  CHECK(k.finished());
  CHECK(k.finish_time() < 60.0);
  CHECK(k.track_limits() == 0);
  CHECK(k.illegal_lane_changes() == 0);
  MESSAGE("oval, 2 laps alone: " << k.finish_time() << " s");
}

TEST_CASE("mcts-stanley finishes the complex track against lane followers") {
  const auto c = race("complex", 1, {"mcts-stanley", "lane-follower", "mcts-stanley", "lane-follower"});
  const Track track = Track::load(c.track());
  const proto::Results r = drive(track, c);
  for (uint32_t kart : {1u, 3u}) {
    CAPTURE(kart);
    const auto& k = result_of(r, kart);
    CHECK(k.finished());
    CHECK(k.illegal_lane_changes() == 0);
  }
}
