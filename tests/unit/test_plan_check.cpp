// Which plans the server takes: bounded by the race's horizon and the track.
#include <doctest/doctest.h>

#include <limits>

#include "common/track.h"
#include "server/plan_check.h"

using namespace pitwall;
using sim::PlanProblem;

namespace {

proto::RaceConfig race() {
  proto::RaceConfig c;
  c.set_track(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  c.set_laps(2);
  for (uint32_t id : {1u, 2u}) {
    auto* k = c.add_karts();
    k->set_id(id);
    k->set_team(id);
    k->set_controller("x");
  }
  return c;
}

// Kart 1's plan: `n` waypoints from passage 1, and one for kart 2.
proto::Plan plan_of(int n) {
  proto::Plan p;
  p.set_kart(1);
  for (int i = 0; i < n; ++i) {
    auto* w = p.add_waypoints();
    w->set_passed(static_cast<uint32_t>(i + 1));
    w->set_checkpoint(static_cast<uint32_t>(i % 4));
    w->set_lane(1);
    w->set_speed(10);
  }
  auto* o = p.add_others();
  o->set_kart(2);
  *o->add_waypoints() = p.waypoints(0);
  return p;
}

}  // namespace

TEST_CASE("a plan within the race's horizon is taken, longer, out of range or non-finite ones are refused") {
  const auto config = race();
  const Track track = Track::load(config.track());
  const uint64_t horizon = sim::plan_horizon(config, track);
  CHECK(horizon == 3u * static_cast<uint64_t>(track.num_checkpoints()));  // (2 laps + 1) x checkpoints
  CHECK(sim::check_plan(plan_of(8), config, track) == PlanProblem::None);
  CHECK(sim::check_plan(plan_of(static_cast<int>(horizon)), config, track) == PlanProblem::None);
  CHECK(sim::check_plan(plan_of(static_cast<int>(horizon) + 1), config, track) == PlanProblem::BeyondHorizon);
  CHECK(sim::check_plan(plan_of(sim::kMaxPlanWaypoints + 1), config, track) == PlanProblem::TooLong);
  auto p = plan_of(4);
  p.mutable_waypoints(3)->set_passed(static_cast<uint32_t>(horizon) + 1);
  CHECK(sim::check_plan(p, config, track) == PlanProblem::BeyondHorizon);
  p = plan_of(4);
  p.mutable_waypoints(2)->set_lane(static_cast<uint32_t>(track.num_lanes()));
  CHECK(sim::check_plan(p, config, track) == PlanProblem::Invalid);
  p = plan_of(4);
  p.mutable_waypoints(1)->set_checkpoint(static_cast<uint32_t>(track.num_checkpoints()));
  CHECK(sim::check_plan(p, config, track) == PlanProblem::Invalid);
  p = plan_of(4);
  p.mutable_waypoints(0)->set_speed(std::numeric_limits<double>::quiet_NaN());
  CHECK(sim::check_plan(p, config, track) == PlanProblem::Invalid);
  p = plan_of(4);
  p.mutable_others(0)->mutable_waypoints(0)->set_time(std::numeric_limits<double>::infinity());
  CHECK(sim::check_plan(p, config, track) == PlanProblem::Invalid);
  p = plan_of(4);
  p.mutable_others(0)->set_kart(9);  // no such kart
  CHECK(sim::check_plan(p, config, track) == PlanProblem::Invalid);
  p = plan_of(4);
  *p.add_others() = p.others(0);  // more others than the race has
  CHECK(sim::check_plan(p, config, track) == PlanProblem::Invalid);
}
