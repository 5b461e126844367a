// The plan gate (agents/controllers/plan_gate.h): the plan is handed on only
// while a kart of another team is ahead by more than a kart length and at
// most plan_gap metres, and (plan_curves 0) the kart is on a straight before
// a straight; mcts-lqng wears it.
#include <doctest/doctest.h>

#include "agents/controller.h"
#include "agents/controllers/plan_gate.h"
#include "common/config.h"

using namespace pitwall;

namespace {

const std::string kOval = std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track";

// Ego (team 1) at `ego_s` (on the oval's 20 m straight at s = 100) and one
// more kart at ego's s + `ahead`.
proto::WorldState two_karts(const Track& track, uint32_t other_team, double ahead, double ego_s = 100.0) {
  proto::WorldState w;
  auto* me = w.add_karts();
  me->set_kart(1);
  me->set_team(1);
  me->set_s(ego_s);
  auto* other = w.add_karts();
  other->set_kart(2);
  other->set_team(other_team);
  other->set_s(track.wrap(ego_s + ahead));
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

proto::RaceConfig one_kart() {
  proto::RaceConfig config;
  config.set_track(kOval);
  auto* k = config.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller("plan-gate-test");
  return config;
}

using Values = google::protobuf::Map<std::string, std::string>;

// A Recorder wearing the gate with parameters `values` (`tracker` is
// `inner` itself where the gate is off).
struct Worn {
  std::unique_ptr<Tracker> tracker;
  Recorder* inner;
};

Worn wear(const Track& track, const Values& values) {
  const proto::RaceConfig config = one_kart();
  const Params params(values, "plan-gate-test", {&kPlanGatePart});
  ControllerContext ctx{track, config, config.karts(0), 0, params};
  auto inner = std::make_unique<Recorder>();
  Recorder* seen = inner.get();
  return Worn{wear_plan_gate(ctx, std::move(inner)), seen};
}

// Whether the gate with parameters `values` hands the plan on in `state`.
bool handed(const Track& track, const Values& values, const proto::WorldState& state) {
  const Worn worn = wear(track, values);
  const proto::Plan plan;
  worn.tracker->control(state, &plan);
  return worn.inner->had_plan;
}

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
  const Values defaults;  // plan_gap 15 m; a kart is 2 m long
  CHECK(handed(track, defaults, two_karts(track, 2, 10.0)));
  CHECK_FALSE(handed(track, defaults, two_karts(track, 2, 40.0)));
  CHECK_FALSE(handed(track, defaults, two_karts(track, 2, 1.0)));  // alongside: within a kart length

  Values off;
  off["plan_gap"] = "0.0";
  const Worn ungated = wear(track, off);
  CHECK(ungated.tracker.get() == ungated.inner);
}

TEST_CASE("the plan gate hands a pass on only on a straight before a straight, unless plan_curves is 1") {
  // The oval: straight 0-60 m (checkpoints 0-5), curve 60-91.4 m (6-7),
  // straight 91.4-111.4 m (8-9), curve from 111.4 m.
  const Track track = Track::load(kOval);
  CHECK(on_straights(track, 20.0));         // checkpoint 2, then 3: straights
  CHECK_FALSE(on_straights(track, 55.0));   // checkpoint 5, then the curve's 6
  CHECK_FALSE(on_straights(track, 70.0));   // in the curve
  CHECK_FALSE(on_straights(track, 105.0));  // checkpoint 9, then the curve's 10
  const Values defaults;
  Values curves;
  curves["plan_curves"] = "1";
  CHECK(handed(track, defaults, two_karts(track, 2, 10.0, 20.0)));
  CHECK_FALSE(handed(track, defaults, two_karts(track, 2, 10.0, 55.0)));
  CHECK_FALSE(handed(track, defaults, two_karts(track, 2, 10.0, 70.0)));
  CHECK(handed(track, curves, two_karts(track, 2, 10.0, 70.0)));
  CHECK(handed(track, curves, two_karts(track, 2, 10.0, 55.0)));
}
