// LQ Nash game controllers (agents/controllers/lqng.cpp) driving headless
// races (RaceSim, no DDS) through the agent's ControlLoop, so planned
// controllers get their plans on the lockstep schedule.
#include <doctest/doctest.h>

#include <cstdio>
#include <memory>

#include "agents/control_loop.h"
#include "agents/controller.h"
#include "common/raceline.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

std::string source(const std::string& rel) { return std::string(PITWALL_SOURCE_DIR) + "/" + rel; }

proto::KartConfig* add_kart(proto::RaceConfig& c, uint32_t id, uint32_t team, const std::string& controller) {
  auto* k = c.add_karts();
  k->set_id(id);
  k->set_team(team);
  k->set_controller(controller);
  if (controller.find("lqng") != std::string::npos)
    (*k->mutable_params())["raceline"] = source("tracks/complex.raceline");
  return k;
}

proto::RaceConfig base_config(int laps, double time_limit) {
  proto::RaceConfig c;
  c.set_track("complex");
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(time_limit);
  c.set_mode(proto::MODE_LOCKSTEP);
  return c;
}

proto::Results drive(const Track& track, const proto::RaceConfig& config) {
  sim::RaceSim sim(track, config);
  std::vector<std::unique_ptr<ControlLoop>> loops;
  for (int i = 0; i < sim.num_karts(); ++i)
    loops.push_back(
        std::make_unique<ControlLoop>(make_controller(track, config, i), config, i, [](const proto::Plan&) {}));
  const int per_state = ticks_per_state(config);
  proto::WorldState state;
  while (!sim.over()) {
    sim.fill_state(state);
    for (int i = 0; i < sim.num_karts(); ++i) {
      const Controls c = loops[static_cast<size_t>(i)]->on_state(state);
      sim.set_control(i, Controls{c.throttle, c.steer});
    }
    for (int t = 0; t < per_state && !sim.over(); ++t) sim.step();
  }
  return sim.results();
}

void print(const char* what, const proto::Results& r) {
  for (const auto& k : r.karts())
    std::printf("  %-28s kart %u team %u: %s %.2f s, walls %u, at fault %u, illegal lane changes %u\n", what, k.kart(),
                k.team(), k.finished() ? "finished" : "DNF", k.finish_time(), k.track_limits(), k.collisions_at_fault(),
                k.illegal_lane_changes());
}

}  // namespace

TEST_CASE("fixed-lqng alone completes 3 laps of the complex track without touching a wall") {
  const Track track = Track::load(source("tracks/complex.track"));
  proto::RaceConfig c = base_config(3, 200);
  add_kart(c, 1, 1, "fixed-lqng");
  const auto r = drive(track, c);
  print("fixed-lqng alone", r);
  REQUIRE(r.karts_size() == 1);
  CHECK(r.karts(0).finished());
  CHECK(r.karts(0).track_limits() == 0);
  // Faster than the centre-line profile allows (35.8 s a flying lap at the physical limit):
  // the racing line is used.
  CHECK(r.karts(0).finish_time() < 3 * 35.8);
}

TEST_CASE("mcts-lqng alone completes 3 laps of the complex track without touching a wall") {
  const Track track = Track::load(source("tracks/complex.track"));
  proto::RaceConfig c = base_config(3, 200);
  auto* k = add_kart(c, 1, 1, "mcts-lqng");
  (*k->mutable_params())["iterations"] = "3000";
  (*k->mutable_params())["plan_gap"] = "0";  // drive every plan: alone the gate would hand none
  const auto r = drive(track, c);
  print("mcts-lqng alone", r);
  REQUIRE(r.karts_size() == 1);
  CHECK(r.karts(0).finished());
  CHECK(r.karts(0).track_limits() == 0);
}

TEST_CASE("2v2: mcts-lqng (team 1) against fixed-lqng (team 2) finishes") {
  const Track track = Track::load(source("tracks/complex.track"));
  proto::RaceConfig c = base_config(3, 150);
  for (uint32_t id = 1; id <= 4; ++id) {
    auto* k = add_kart(c, id, id <= 2 ? 1 : 2, id <= 2 ? "mcts-lqng" : "fixed-lqng");
    if (id <= 2) (*k->mutable_params())["iterations"] = "3000";
  }
  const auto r = drive(track, c);
  print("2v2 mcts-lqng v fixed-lqng", r);
  REQUIRE(r.karts_size() == 4);
  int finished = 0;
  for (const auto& kr : r.karts()) finished += kr.finished() ? 1 : 0;
  CHECK(finished == 4);
  CHECK(r.teams_size() == 2);
}

TEST_CASE("four fixed-lqng karts race 3 laps: all finish, no wall contact, no collision at fault") {
  const Track track = Track::load(source("tracks/complex.track"));
  proto::RaceConfig c = base_config(3, 150);
  for (uint32_t id = 1; id <= 4; ++id) add_kart(c, id, id % 2 == 1 ? 1 : 2, "fixed-lqng");
  const auto r = drive(track, c);
  print("4 x fixed-lqng", r);
  REQUIRE(r.karts_size() == 4);
  for (const auto& k : r.karts()) {
    CAPTURE(k.kart());
    CHECK(k.finished());
    CHECK(k.track_limits() == 0);
    CHECK(k.collisions_at_fault() == 0);
  }
}
