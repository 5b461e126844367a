// The plan gate (agents/controllers/plan_gate.h): the plan is handed on only
// while a kart of another team is ahead by more than a kart length and at
// most plan_gap metres; mcts-lqng wears it.
#include <doctest/doctest.h>

#include "agents/controller.h"
#include "agents/controllers/plan_gate.h"
#include "common/config.h"

using namespace pitwall;

namespace {

const std::string kOval = std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track";

// Ego (team 1) at s = 100 and one more kart at ego's s + `ahead`.
proto::WorldState two_karts(const Track& track, uint32_t other_team, double ahead) {
  proto::WorldState w;
  auto* me = w.add_karts();
  me->set_kart(1);
  me->set_team(1);
  me->set_s(100.0);
  auto* other = w.add_karts();
  other->set_kart(2);
  other->set_team(other_team);
  other->set_s(track.wrap(100.0 + ahead));
  return w;
}

// Records whether it was handed a plan.
class Recorder : public Tracker {
 public:
  Controls control(const proto::WorldState&, const proto::Plan* plan) override {
    had_plan = plan != nullptr;
    return {};
  }
  bool had_plan = false;
};

}  // namespace

TEST_CASE("rival_ahead: another team's kart ahead by more than min_gap and at most max_gap") {
  const Track track = Track::load(kOval);
  CHECK(rival_ahead(track, two_karts(track, 2, 10.0), 0, 2.0, 15.0));
  CHECK(rival_ahead(track, two_karts(track, 2, 15.0), 0, 2.0, 15.0));        // at max_gap
  CHECK_FALSE(rival_ahead(track, two_karts(track, 2, 15.5), 0, 2.0, 15.0));  // too far
  CHECK_FALSE(rival_ahead(track, two_karts(track, 2, 1.0), 0, 2.0, 15.0));   // alongside
  CHECK_FALSE(rival_ahead(track, two_karts(track, 2, -5.0), 0, 2.0, 15.0));  // behind
  CHECK_FALSE(rival_ahead(track, two_karts(track, 1, 10.0), 0, 2.0, 15.0));  // a teammate
  proto::WorldState done = two_karts(track, 2, 10.0);
  done.mutable_karts(1)->set_finished(true);
  CHECK_FALSE(rival_ahead(track, done, 0, 2.0, 15.0));
  // Across the finish line: ego near the end of the lap, the rival past it.
  proto::WorldState wrap = two_karts(track, 2, 0.0);
  wrap.mutable_karts(0)->set_s(track.length() - 4.0);
  wrap.mutable_karts(1)->set_s(4.0);
  CHECK(rival_ahead(track, wrap, 0, 2.0, 15.0));
}

TEST_CASE("the plan gate hands the plan on only for a pass, and plan_gap 0 wears no gate") {
  const Track track = Track::load(kOval);
  proto::RaceConfig config;
  config.set_track(kOval);
  auto* k = config.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller("plan-gate-test");
  const proto::Plan plan;
  google::protobuf::Map<std::string, std::string> values;  // plan_gap 15 m; a kart is 2 m long
  const Params params(values, "plan-gate-test", {&kPlanGatePart});
  ControllerContext ctx{track, config, config.karts(0), 0, params};
  auto inner = std::make_unique<Recorder>();
  Recorder* seen = inner.get();
  const auto gated = wear_plan_gate(ctx, std::move(inner));
  gated->control(two_karts(track, 2, 10.0), &plan);
  CHECK(seen->had_plan);
  gated->control(two_karts(track, 2, 40.0), &plan);
  CHECK_FALSE(seen->had_plan);
  gated->control(two_karts(track, 2, 1.0), &plan);  // alongside: within a kart length
  CHECK_FALSE(seen->had_plan);

  values["plan_gap"] = "0.0";
  const Params off(values, "plan-gate-test", {&kPlanGatePart});
  ControllerContext ctx_off{track, config, config.karts(0), 0, off};
  auto plain = std::make_unique<Recorder>();
  Recorder* plain_seen = plain.get();
  const auto ungated = wear_plan_gate(ctx_off, std::move(plain));
  CHECK(ungated.get() == plain_seen);
}
