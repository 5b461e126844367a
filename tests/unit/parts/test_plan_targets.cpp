// The plan reader and the target sources (agents/parts).
#include <doctest/doctest.h>

#include <string>

#include "agents/parts/plan_reader.h"
#include "agents/parts/targets.h"
#include "common/raceline.h"

using namespace pitwall;

namespace {

proto::Waypoint waypoint(uint32_t checkpoint, uint32_t passed, uint32_t lane, double speed) {
  proto::Waypoint w;
  w.set_checkpoint(checkpoint);
  w.set_passed(passed);
  w.set_lane(lane);
  w.set_speed(speed);
  return w;
}

// Kart 7 plans passages 4, 5, 6 (lanes 0, 1, 2) and predicts kart 9's 3 and 4.
proto::Plan example_plan() {
  proto::Plan p;
  p.set_kart(7);
  for (uint32_t i = 0; i < 3; ++i) *p.add_waypoints() = waypoint(4 + i, 4 + i, i, 8.0 + i);
  auto* other = p.add_others();
  other->set_kart(9);
  *other->add_waypoints() = waypoint(3, 3, 3, 6.0);
  *other->add_waypoints() = waypoint(4, 4, 2, 7.0);
  return p;
}

}  // namespace

TEST_CASE("plan reader: the waypoint of a passage, the next one, whose they are") {
  const proto::Plan p = example_plan();
  REQUIRE(plan::waypoint_at(p.waypoints(), 5) != nullptr);
  CHECK(plan::waypoint_at(p.waypoints(), 5)->lane() == 1);
  CHECK(plan::waypoint_at(p.waypoints(), 3) == nullptr);  // before the plan
  CHECK(plan::waypoint_at(p.waypoints(), 7) == nullptr);  // beyond it
  // A kart that has passed 4 checkpoints heads for its 5th passage.
  CHECK(plan::next_waypoint(p.waypoints(), 4) == plan::waypoint_at(p.waypoints(), 5));
  CHECK(plan::next_waypoint(p.waypoints(), 6) == nullptr);
  CHECK(plan::waypoints_of(p, 7) == &p.waypoints());
  REQUIRE(plan::waypoints_of(p, 9) != nullptr);
  CHECK(plan::next_waypoint(*plan::waypoints_of(p, 9), 3)->speed() == 7.0);
  CHECK(plan::waypoints_of(p, 8) == nullptr);
}

TEST_CASE("target sources: plan (held past its end), racing line, checkpoints") {
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  const RacingLine line = load_racing_line(racing_line_path(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track"));
  const proto::Plan p = example_plan();
  proto::KartState me;
  me.set_kart(7);
  me.set_passed(4);
  me.set_checkpoint(4);
  me.set_lane(3);
  me.set_s(track.checkpoint(4).s + 1.0);

  const TargetSource plan_source(TargetKind::Plan, track, &line, 15.0);
  const auto t = plan_source.ahead(me, &p, 4);
  REQUIRE(t.size() == 4);
  CHECK(t[0].offset == track.lane_offset(1));  // passage 5
  CHECK(t[0].speed == 9.0);
  CHECK(t[1].offset == track.lane_offset(2));  // passage 6
  CHECK(t[2].offset == track.lane_offset(2));  // beyond the plan: the last one held
  CHECK(t[3].speed == 10.0);
  // Without a plan: the kart's own lane at the racing line's speed where it is.
  const auto none = plan_source.ahead(me, nullptr, 2);
  CHECK(none[0].offset == track.lane_offset(3));
  CHECK(none[1].speed == line.speed_at(me.s()));
  CHECK(plan_source.at_passage(&p, 6, 6).speed == 10.0);
  CHECK(plan_source.at_passage(&p, 9, 9).speed == 15.0);  // no waypoint: centre line, top speed

  const TargetSource line_source(TargetKind::RacingLine, track, &line, 15.0);
  const double s5 = track.checkpoint(5).s;
  CHECK(line_source.ahead(me, &p, 1)[0].offset == line.offset_at(s5));  // the plan is ignored
  CHECK(line_source.at_passage(nullptr, 5, 5).speed == line.speed_at(s5));

  const TargetSource centres(TargetKind::Checkpoints, track, nullptr, 15.0);
  for (const Target& c : centres.ahead(me, &p, 3)) {
    CHECK(c.offset == 0.0);
    CHECK(c.speed == 15.0);
  }
  CHECK_THROWS(TargetSource(TargetKind::Plan, track, nullptr, 15.0));
}
