// The recorder: plans enter the replay in (effective tick, kart) order and
// only while their kart races; the replay's results carry no wall time or
// latency; latency statistics from publish and answer times.
#include <doctest/doctest.h>

#include <filesystem>

#include "common/replay.h"
#include "server/recorder.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

namespace {

proto::RaceConfig two_karts() {
  proto::RaceConfig cfg;
  for (uint32_t id : {3u, 5u}) {
    auto* k = cfg.add_karts();
    k->set_id(id);
    k->set_team(1);
    k->set_controller("x");
  }
  return cfg;
}

proto::Plan plan(uint32_t kart, uint64_t effective) {
  proto::Plan p;
  p.set_kart(kart);
  p.set_effective_tick(effective);
  return p;
}

}  // namespace

TEST_CASE("recorder: plans in (effective tick, kart) order, none after the kart stopped, results last") {
  const auto dir = test::scratch_dir("pitwall-test-recorder") / "out";
  const auto cfg = two_karts();
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  ServerOptions options;
  options.out_dir = dir.string();
  sim::ControlDesk desk(cfg);  // its KartSlots carry the stop ticks
  desk.update_racing(0, {true, true});
  sim::Recorder rec(cfg, track, options);
  // Arrival order differs from the replay's order.
  rec.plan(plan(5, 20));
  rec.plan(plan(5, 10));
  rec.plan(plan(3, 30));
  rec.plan(plan(3, 10));
  rec.flush_plans(15, desk.karts());          // (10, 3), (10, 5)
  desk.update_racing(25, {false, true});      // kart 3 stops at tick 25: its plan for 30 was never in force
  rec.flush_plans(UINT64_MAX, desk.karts());  // (20, 5)
  const auto t = sim::Recorder::time_point{} + std::chrono::seconds(5);
  rec.published(10, t);
  rec.answered(10, t + std::chrono::microseconds(500));
  rec.answered(11, t);  // no such state published: not a sample
  proto::Results results;
  results.set_ticks(99);
  rec.close(results, 12.5);
  CHECK(results.wall_time() == 12.5);
  CHECK(results.control_latency().samples() == 1);
  CHECK(results.control_latency().p50_us() == doctest::Approx(500.0));

  ReplayReader reader((dir / "race.replay").string());
  proto::ReplayRecord r;
  std::vector<std::pair<uint64_t, uint32_t>> plans;
  REQUIRE(reader.next(r));
  CHECK(r.has_header());
  proto::Results in_replay;
  while (reader.next(r)) {
    if (r.has_plan()) plans.emplace_back(r.plan().effective_tick(), r.plan().kart());
    if (r.has_results()) in_replay = r.results();
  }
  CHECK(plans == std::vector<std::pair<uint64_t, uint32_t>>{{10, 3}, {10, 5}, {20, 5}});
  CHECK(in_replay.ticks() == 99);
  CHECK(in_replay.wall_time() == 0.0);  // not deterministic: not in the replay
  CHECK_FALSE(in_replay.has_control_latency());
  std::filesystem::remove_all(dir);
}
