// The follow guard (agents/parts/follow_guard.h): the required gap by hand,
// and the throttle cap on kart states behind, beside and ahead of another.
#include <doctest/doctest.h>

#include "agents/parts/follow_guard.h"
#include "common/config.h"

using namespace pitwall;

namespace {

std::string oval() { return std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track"; }

proto::RaceConfig race() {
  proto::RaceConfig c;
  c.set_track(oval());
  for (uint32_t id : {1u, 2u}) {
    auto* k = c.add_karts();
    k->set_id(id);
    k->set_team(1);
    k->set_controller("mcts-rl");
  }
  return c;
}

Params params(const std::map<std::string, std::string>& values = {}) {
  google::protobuf::Map<std::string, std::string> m;
  for (const auto& [k, v] : values) m[k] = v;
  return Params(m, "test", {&kFollowGuardPart});
}

// Kart 0 at s with speed v, kart 1 at s + ahead, offset apart, speed w.
proto::WorldState two(double s, double v, double ahead, double offset, double w) {
  proto::WorldState st;
  auto* a = st.add_karts();
  a->set_kart(1);
  a->set_s(s);
  a->set_speed(v);
  auto* b = st.add_karts();
  b->set_kart(2);
  b->set_s(s + ahead);
  b->set_offset(offset);
  b->set_speed(w);
  return st;
}

}  // namespace

TEST_CASE("the required gap: s1 + margin + closing x time + closing^2 / (2 max_brake)") {
  const auto config = race();
  const Track track = Track::load(oval());
  const FollowGuard g(track, config, params());
  // Defaults: s1 0.3, margin 0.3, time 1 s, max_brake 16: closing 4 m/s needs 0.6 + 4 + 16/32 = 5.1 m.
  CHECK(g.required_gap(10.0, 4.0) == doctest::Approx(5.1));
  CHECK(g.required_gap(10.0, 0.0) == doctest::Approx(0.6));
  CHECK(g.required_gap(10.0, -3.0) == doctest::Approx(0.6));  // opening: the margin alone
  // Side by side (ahead by at most behind_margin 0.5 m) the rules ask s0 (0.05 m), not s1.
  CHECK(g.required_gap(0.4, 0.0) == doctest::Approx(0.35));
}

TEST_CASE("behind a kart it closes on: brake, and far enough, beside or ahead: free") {
  const auto config = race();
  const Track track = Track::load(oval());
  const FollowGuard g(track, config, params());
  // 2 m kart: 5 m ahead is a 3 m body gap, under the 5.1 m closing at 4 m/s needs.
  auto cap = g.throttle_cap(two(50, 15, 5, 0, 11), 0);
  REQUIRE(cap.has_value());
  CHECK(*cap == doctest::Approx(-0.5));
  // The same gap at the same speed: 0.6 m needed, 3 m kept.
  CHECK_FALSE(g.throttle_cap(two(50, 15, 5, 0, 15), 0).has_value());
  // 1.5 m body gap at the same speed: under the margin, hold (no brake).
  cap = g.throttle_cap(two(50, 15, 2.1, 0, 15), 0);
  REQUIRE(cap.has_value());
  CHECK(*cap == doctest::Approx(0.0));
  // Beside: 1.3 m apart sideways (width 0.9 + 0.3 = 1.2): free.
  CHECK_FALSE(g.throttle_cap(two(50, 15, 5, 1.3, 11), 0).has_value());
  // The kart ahead is not guarded by the one behind it.
  CHECK_FALSE(g.throttle_cap(two(50, 15, 5, 0, 11), 1).has_value());
  // Across the start line: s wraps.
  const double len = track.length();
  auto across = two(len - 2, 15, 5, 0, 11);
  across.mutable_karts(1)->set_s(3.0);
  CHECK(g.throttle_cap(across, 0).has_value());
}

TEST_CASE("time 0 turns the guard off, and a finished kart ahead is not guarded against") {
  const auto config = race();
  const Track track = Track::load(oval());
  CHECK_FALSE(FollowGuard(track, config, params({{"follow_guard_time", "0"}})).throttle_cap(two(50, 15, 2.1, 0, 5), 0));
  auto st = two(50, 15, 2.1, 0, 5);
  st.mutable_karts(1)->set_finished(true);
  CHECK_FALSE(FollowGuard(track, config, params()).throttle_cap(st, 0).has_value());
  CHECK_THROWS_AS(FollowGuard(track, config, params({{"follow_guard_brake", "2"}})), ConfigError);
}
