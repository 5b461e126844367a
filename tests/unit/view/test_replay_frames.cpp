#include <doctest/doctest.h>

#include "common/config.h"
#include "common/textproto.h"
#include "common/track.h"
#include "tools/view/replay_frames.h"

using namespace pitwall;
using namespace pitwall::view;

namespace {

proto::ReplayRecord header() {
  proto::RaceConfig config;
  config.set_track(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  for (uint32_t id : {5u, 9u}) {
    auto* k = config.add_karts();
    k->set_id(id);
    k->set_team(id);
    k->set_controller("lane-follower");
  }
  config.mutable_timing()->set_physics_hz(100);
  config.mutable_timing()->set_state_hz(50);  // a state every 2 ticks
  proto::ReplayRecord rec;
  rec.mutable_header()->set_format("pitwall-replay-1");
  rec.mutable_header()->set_config_text(to_text(config));
  rec.mutable_header()->set_track_text(to_text(Track::load(config.track()).spec()));
  return rec;
}

proto::ReplayRecord state(uint64_t tick) {
  proto::ReplayRecord rec;
  auto* w = rec.mutable_state();
  w->set_tick(tick);
  w->set_time(0.01 * static_cast<double>(tick));
  w->set_phase(proto::PHASE_RUNNING);
  for (uint32_t id : {5u, 9u}) w->add_karts()->set_kart(id);
  return rec;
}

proto::Event checkpoint(uint32_t kart, uint32_t cp, double time) {
  proto::Event e;
  e.set_kind(proto::Event::CHECKPOINT);
  e.set_kart(kart);
  e.set_checkpoint(cp);
  e.set_time(time);
  return e;
}

}  // namespace

TEST_CASE("replay frames: one state per state period, events of skipped ticks carried, checkpoint times rebuilt") {
  FrameBuilder b;
  b.add(header());
  b.add(state(0));
  auto s1 = state(1);
  *s1.mutable_state()->add_events() = checkpoint(9, 1, 0.01);
  b.add(s1);
  auto s2 = state(2);
  *s2.mutable_state()->add_events() = checkpoint(5, 1, 0.02);
  b.add(s2);
  b.add(state(3));
  proto::ReplayRecord plan;
  plan.mutable_plan()->set_kart(5);
  b.add(plan);
  b.add(state(4));
  auto s5 = state(5);
  *s5.mutable_state()->add_events() = checkpoint(9, 2, 0.05);
  b.add(s5);
  proto::ReplayRecord results;
  results.mutable_results()->set_ticks(5);
  b.add(results);
  const auto f = b.finish();

  REQUIRE(f.states.size() == 4);  // ticks 0, 2, 4 and the last, 5
  CHECK(f.states[0].tick() == 0);
  CHECK(f.states[1].tick() == 2);
  CHECK(f.states[2].tick() == 4);
  CHECK(f.states[3].tick() == 5);
  REQUIRE(f.states[1].events_size() == 2);  // tick 1's event rides with tick 2's
  CHECK(f.states[1].events(0).kart() == 9);
  CHECK(f.states[1].events(1).kart() == 5);
  CHECK(f.states[2].events_size() == 0);
  const auto& k9 = f.states[3].karts(1);
  REQUIRE(k9.checkpoint_times_size() == f.track.checkpoints_size());
  CHECK(k9.checkpoint_times(0) < 0);  // never passed
  CHECK(k9.checkpoint_times(1) == doctest::Approx(0.01));
  CHECK(k9.checkpoint_times(2) == doctest::Approx(0.05));
  CHECK(f.states[0].karts(1).checkpoint_times(1) < 0);  // not yet at tick 0
  CHECK(f.plans.size() == 1);
  REQUIRE(f.results);
  CHECK(f.results->ticks() == 5);
  CHECK(f.config.karts_size() == 2);
  CHECK(f.track.length() == doctest::Approx(Track::load(f.config.track()).length()));
  CHECK(f.track.centre_size() > 10);
}

TEST_CASE("replay frames: a replay without a header first is refused") {
  FrameBuilder b;
  CHECK_THROWS_AS(b.add(state(0)), std::runtime_error);
  CHECK_THROWS_AS(b.finish(), std::runtime_error);
}

TEST_CASE("replay_json holds the race, the track, the states and the results") {
  FrameBuilder b;
  b.add(header());
  b.add(state(0));
  const std::string json = replay_json(b.finish());
  CHECK(json.rfind("{\"race\":{\"source\":\"replay\"", 0) == 0);
  CHECK(json.find("\"name\":\"kart5\"") != std::string::npos);   // display names filled in
  CHECK(json.find("\"points\":[10,7.5]") != std::string::npos);  // points table filled in
  CHECK(json.find("\"states\":[{") != std::string::npos);
  CHECK(json.find("\"results\":null}") != std::string::npos);
}
