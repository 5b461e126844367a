// The lane follower drives whole races headless (RaceSim, no DDS): it must
// finish laps of both tracks in every lane without touching a wall.
#include <doctest/doctest.h>

#include <cstdio>

#include "agents/controller.h"
#include "common/textproto.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

proto::RaceConfig solo_config(const std::string& track, int lane, int laps) {
  proto::RaceConfig c;
  c.set_track(track);
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(300);
  auto* k = c.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller("lane-follower");
  (*k->mutable_params())["lane"] = std::to_string(lane);
  return c;
}

// Runs a race with trackers stepping at the state rate, as the agents do.
proto::Results drive(const Track& track, const proto::RaceConfig& config) {
  sim::RaceSim sim(track, config);
  std::vector<Controller> controllers;
  for (int i = 0; i < sim.num_karts(); ++i) controllers.push_back(make_controller(track, config, i));
  const int per_state = 2;
  proto::WorldState state;
  while (!sim.over()) {
    sim.fill_state(state);
    for (int i = 0; i < sim.num_karts(); ++i) {
      const Controls c = controllers[static_cast<size_t>(i)].tracker->control(state, nullptr);
      sim.set_control(i, Controls{c.throttle, c.steer});
    }
    for (int t = 0; t < per_state && !sim.over(); ++t) sim.step();
  }
  return sim.results();
}

}  // namespace

TEST_CASE("lane follower finishes 3 laps of every track in every lane without touching a wall") {
  for (const char* name : {"oval", "oval-cw", "oval-large", "complex"}) {
    const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/" + name + ".track");
    for (int lane = 0; lane < track.num_lanes(); ++lane) {
      CAPTURE(name);
      CAPTURE(lane);
      const auto r = drive(track, solo_config(track.name(), lane, 3));
      REQUIRE(r.karts_size() == 1);
      const auto& k = r.karts(0);
      std::printf("  %-12s lane %d: 3 laps in %.2f s (%.2f m/s average)\n", name, lane, k.finish_time(),
                  3 * track.length() / k.finish_time());
      CHECK(k.finished());
      CHECK(k.track_limits() == 0);
      CHECK(k.illegal_lane_changes() == 0);
    }
  }
}

TEST_CASE("lane follower does not run into a slower kart ahead in its lane") {
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  // Grid: slot 0 (front, lane 2), slot 1 (front, lane 1), slot 2 (10 m back, lane 2).
  proto::RaceConfig c = solo_config(track.name(), 2, 2);
  auto* slow = c.add_karts();
  slow->set_id(2);
  slow->set_team(2);
  slow->set_controller("lane-follower");
  (*slow->mutable_params())["lane"] = "2";
  (*slow->mutable_params())["max_speed"] = "8";
  // Kart 2 (slot 1) starts beside kart 1; give kart 2 the pole row ahead:
  c.mutable_karts(0)->set_grid_slot(2);
  c.mutable_karts(1)->set_grid_slot(0);
  auto* third = c.add_karts();  // fills slot 1 on the far lane
  third->set_id(3);
  third->set_team(3);
  third->set_controller("lane-follower");
  third->set_grid_slot(1);
  (*third->mutable_params())["lane"] = "0";
  const auto r = drive(track, c);
  // Kart 1 (15 m/s) must have caught the 8 m/s kart ahead and stayed behind it.
  REQUIRE(r.karts_size() == 3);
  CHECK(r.karts(0).kart() == 3);
  CHECK(r.karts(1).kart() == 2);
  CHECK(r.karts(2).kart() == 1);
  for (const auto& k : r.karts()) {
    CAPTURE(k.kart());
    CHECK(k.finished());
    CHECK(k.collisions_at_fault() == 0);
  }
}
