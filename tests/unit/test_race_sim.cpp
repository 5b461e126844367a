// The race simulation: the grid, the time limit, finished karts leaving.
#include <doctest/doctest.h>

#include "server/race_sim.h"

using namespace pitwall;

namespace {

proto::RaceConfig four_karts() {
  proto::RaceConfig c;
  c.set_track("oval");
  for (uint32_t i = 1; i <= 4; ++i) {
    auto* k = c.add_karts();
    k->set_id(i);
    k->set_team(1 + (i + 1) % 2);
    k->set_controller("lane-follower");
  }
  return c;
}

}  // namespace

TEST_CASE("grid: the paper's set-up, two karts on checkpoint 0 and two 10 m ahead in the middle lanes") {
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  const auto grid = sim::grid_positions(track, four_karts());
  REQUIRE(grid.size() == 4);
  // Slots 0, 1: front row at s = 10 m; slots 2, 3: back row on checkpoint 0 (s = 0).
  CHECK(grid[0].s == doctest::Approx(10.0));
  CHECK(grid[1].s == doctest::Approx(10.0));
  CHECK(grid[2].s == doctest::Approx(0.0));
  CHECK(grid[3].s == doctest::Approx(0.0));
  // Middle lanes: offsets +1.25 (lane 2) and -1.25 (lane 1).
  CHECK(grid[0].offset == doctest::Approx(1.25));
  CHECK(grid[1].offset == doctest::Approx(-1.25));
  CHECK(grid[2].offset == doctest::Approx(1.25));
  CHECK(grid[3].offset == doctest::Approx(-1.25));
  // Six karts: three rows, the pole 20 m ahead of the line.
  auto six = four_karts();
  for (uint32_t i = 5; i <= 6; ++i) {
    auto* k = six.add_karts();
    k->set_id(i);
    k->set_team(3);
    k->set_controller("x");
  }
  const auto g6 = sim::grid_positions(track, six);
  CHECK(g6[0].s == doctest::Approx(20.0));
  CHECK(g6[5].s == doctest::Approx(0.0));
}

TEST_CASE("karts that do nothing are DNF at the time limit, and the race ends there") {
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  auto c = four_karts();
  c.set_time_limit_s(1.5);
  sim::RaceSim sim(track, c);
  int dnf_events = 0;
  while (!sim.over() && sim.tick() < 1000)
    for (const auto& e : sim.step()) dnf_events += e.kind() == proto::Event::DNF;
  CHECK(sim.tick() == 150);  // 1.5 s at 100 Hz
  CHECK(dnf_events == 4);
  const auto r = sim.results();
  CHECK(r.completed());
  for (const auto& k : r.karts()) {
    CHECK_FALSE(k.finished());
    CHECK(k.points() == 0.0);
  }
}

TEST_CASE("full throttle straight ahead: the kart passes checkpoints and the state says so") {
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  auto c = four_karts();
  sim::RaceSim sim(track, c);
  for (int i = 0; i < 4; ++i) sim.set_control(i, Controls{1.0, 0.0});
  // 3 s: 15 m/s after 2.14 s, about 29 m covered (0.5 * 7 * 2.14^2 + 15 * 0.86).
  for (int t = 0; t < 300; ++t) sim.step();
  proto::WorldState w;
  sim.fill_state(w);
  REQUIRE(w.karts_size() == 4);
  const auto& back = w.karts(2);  // started on checkpoint 0
  CHECK(back.speed() == doctest::Approx(15.0).epsilon(0.01));
  CHECK(back.s() == doctest::Approx(29.0).epsilon(0.02));
  CHECK(back.checkpoint() == 2);  // checkpoints at 0, 10, 20, 30 m on the 60 m straight
  CHECK(back.passed() == 2);
  CHECK(back.checkpoint_times(1) > 0.0);
  CHECK(back.checkpoint_times(5) < 0.0);
}
