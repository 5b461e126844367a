// The tactical plan is what the kart can drive (issue 13): the planner's
// time model against the server's physics, hysteresis on a long straight,
// and the lane-change limit from a count of L - 1. The planner is the
// controllers' (MctsPlanner through the registry), the physics RaceSim's,
// the schedule lockstep's (a plan made at tick T is in force from T + P).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agents/controller.h"
#include "agents/parts/plan_reader.h"
#include "common/config.h"
#include "common/rules.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

std::string track_path(const char* name) { return std::string(PITWALL_SOURCE_DIR) + "/tracks/" + name + ".track"; }

proto::RaceConfig solo(const std::string& track, const std::string& controller, int laps,
                       const std::vector<std::pair<std::string, std::string>>& params = {}) {
  proto::RaceConfig c;
  c.set_track(track);
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(200);
  c.set_mode(proto::MODE_LOCKSTEP);
  c.set_seed(7);
  c.mutable_timing()->set_planner_hz(2.0);
  auto* k = c.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller(controller);
  // Plans the kart drives: alone, mcts-lqng's plan gate would hand it none.
  if (controller == "mcts-lqng") k->mutable_params()->insert({"plan_gap", "0"});
  for (const auto& [key, value] : params) k->mutable_params()->insert({key, value});
  return c;
}

// One kart driven on the lockstep schedule; `on_state` sees every state
// message with the plan just made at that tick (or null).
template <class F>
proto::Results drive(const Track& track, const proto::RaceConfig& config, F on_state) {
  sim::RaceSim sim(track, config);
  Controller ctl = make_controller(track, config, 0);
  const int per_state = ticks_per_state(config);
  const auto period = static_cast<uint64_t>(std::lround(config.timing().physics_hz() / config.timing().planner_hz()));
  std::optional<proto::Plan> pending, in_force;
  proto::WorldState state;
  while (!sim.over()) {
    sim.fill_state(state);
    const proto::Plan* made = nullptr;
    if (ctl.planner && state.tick() % period == 0) {
      in_force = pending;
      pending = ctl.planner->plan(state);
      made = &*pending;
    }
    on_state(state, made);
    const Controls cmd = ctl.tracker->control(state, in_force ? &*in_force : nullptr);
    sim.set_control(0, Controls{cmd.throttle, cmd.steer});
    for (int t = 0; t < per_state && !sim.over(); ++t) sim.step();
  }
  return sim.results();
}

// A rectangle with 100 m straights and the complex track's tightest corner
// (centre radius 6 m, 90 degrees in one checkpoint) at each end.
Track tight_rectangle() {
  proto::Track t;
  t.set_name("tight-rectangle");
  t.set_width(10);
  t.set_checkpoint_spacing(10);
  t.set_lane_change_limit(3);
  for (double length : {100.0, 20.0, 100.0, 20.0}) {
    t.add_segments()->mutable_straight()->set_length(length);
    auto* arc = t.add_segments()->mutable_arc();
    arc->set_radius(6);
    arc->set_angle_deg(-90);
    arc->set_checkpoints(1);
  }
  return Track::from_proto(t);
}

}  // namespace

// Checkpoints 0-9 are the first straight, 10 the corner, 11-12 the short
// straight. The plan made on the first straight at >= 14.5 m/s with the
// corner within its horizon predicts the arrival at checkpoint 12 (the
// corner braked for, driven and left); the sim's time from the kart's last
// checkpoint to there is within 10 % of the prediction.
TEST_CASE("plan into the tightest corner from 15 m/s: predicted time within 10 % of the sim's") {
  const Track track = tight_rectangle();
  for (const char* controller : {"mcts-lqng", "mcts-rl"}) {
    CAPTURE(std::string(controller));
    const auto config = solo("tight-rectangle", controller, 1);
    double t0 = -1.0, predicted = -1.0, achieved = -1.0;
    uint32_t target = 0;
    drive(track, config, [&](const proto::WorldState& s, const proto::Plan* plan) {
      const auto& me = s.karts(0);
      if (plan != nullptr && predicted < 0.0 && me.lap() == 0 && me.checkpoint() >= 4 && me.checkpoint() <= 8 &&
          me.speed() >= 14.5) {
        target = 12;
        if (const proto::Waypoint* w = plan::waypoint_at(plan->waypoints(), target)) {
          predicted = w->time();
          t0 = me.checkpoint_times(static_cast<int>(me.checkpoint()));
        }
      }
      if (predicted >= 0.0 && achieved < 0.0 && me.passed() >= target) achieved = me.checkpoint_times(12);
    });
    REQUIRE(predicted > 0.0);
    REQUIRE(achieved > 0.0);
    MESSAGE(controller << ": predicted " << predicted - t0 << " s, achieved " << achieved - t0 << " s");
    CHECK(std::abs(achieved - predicted) <= 0.1 * (predicted - t0));
  }
}

// Lanes only (no racing line): on the long straight of tracks/long-straight
// the lanes cost the same while the plan's horizon (8 checkpoints) does not
// reach the corner, i.e. at the passages of checkpoints 1-7 and 22-28. Over
// a lap of replans every 0.5 s the kart changes lane there at most once, and
// never illegally anywhere.
TEST_CASE("hysteresis: two lanes of equal cost on a long straight, at most one lane change over a lap") {
  const std::string path = track_path("long-straight");
  const Track track = Track::load(path);
  for (const char* controller : {"mcts-lqng", "mcts-pursuit"}) {
    CAPTURE(std::string(controller));
    std::vector<std::pair<std::string, std::string>> params;
    if (std::string(controller) == "mcts-lqng") params.push_back({"racing_line_choice", "0"});
    const auto config = solo(path, controller, 1, params);
    uint32_t passed = 0, lane = 1000;
    int changes = 0;
    const auto results = drive(track, config, [&](const proto::WorldState& s, const proto::Plan*) {
      const auto& me = s.karts(0);
      if (me.passed() == passed) return;
      passed = me.passed();
      const int cp = static_cast<int>(me.checkpoint());
      const bool equal_cost = (cp >= 1 && cp <= 7) || (cp >= 22 && cp <= 28);
      if (equal_cost && lane != 1000 && me.lane() != lane) ++changes;
      lane = me.lane();
    });
    CHECK(changes <= 1);
    CHECK(results.karts(0).illegal_lane_changes() == 0);
    CHECK(results.karts(0).finished());
  }
}

// The kart on the long straight (checkpoint 2, lane 1) has made L - 1 = 2
// changes: the planner (lane_change_reserve 0, so the L-th change is
// allowed; and its default reserve 1) never schedules two more on that
// straight, counted on the waypoints' lanes by the referee's rule, with and
// without the racing line as a choice, for several seeds.
TEST_CASE("a plan made at count L - 1 never schedules two more changes on that straight") {
  const std::string path = track_path("long-straight");
  const Track track = Track::load(path);
  const int limit = track.lane_change_limit();
  for (const char* reserve : {"0", "1"}) {
    for (const char* line : {"0", "1"}) {
      CAPTURE(std::string(reserve));
      CAPTURE(std::string(line));
      auto config = solo(path, "mcts-lqng", 3, {{"lane_change_reserve", reserve}, {"racing_line_choice", line}});
      Controller ctl = make_controller(track, config, 0);
      for (uint64_t tick = 100; tick < 1100; tick += 100) {
        proto::WorldState w;
        w.set_tick(tick);
        w.set_time(5.0);
        auto* k = w.add_karts();
        k->set_kart(1);
        k->set_team(1);
        k->set_checkpoint(2);
        k->set_passed(2);
        k->set_s(track.checkpoint(2).s + 2.0);
        k->set_offset(track.lane_offset(1));
        k->set_lane(1);
        k->set_lane_changes(static_cast<uint32_t>(limit - 1));
        k->set_on_straight(true);
        k->set_speed(12.0);
        k->set_wear(0.25);
        for (int c = 0; c < track.num_checkpoints(); ++c) k->add_checkpoint_times(c == 2 ? 4.9 : -1.0);
        const proto::Plan plan = ctl.planner->plan(w);
        REQUIRE(plan.waypoints_size() > 0);
        int l = limit - 1, lane = 1, more = 0;
        for (const auto& wp : plan.waypoints()) {
          const int c = static_cast<int>(wp.checkpoint());
          if (c > 15) break;  // the curve: the count resets
          const int l_next =
              next_lane_changes(l, track.is_straight(c - 1), track.is_straight(c), lane, static_cast<int>(wp.lane()));
          CHECK_FALSE(illegal_lane_change(l, l_next, track.is_straight(c), limit));
          if (track.is_straight(c) && static_cast<int>(wp.lane()) != lane) ++more;
          l = l_next;
          lane = static_cast<int>(wp.lane());
        }
        CHECK(more <= 1);
      }
    }
  }
}

// Learned section times (section_time_rate, racing_game/section_times.h):
// mcts-lqng alone over 3 laps of the complex track, the planner's predicted
// arrival 8 checkpoints ahead against the referee's time there. Learning
// from its own passages (rate 0.35) brings the median error down by more
// than a tenth (here 0.12 s against 0.15 s; seed 7, the bench's figures in
// docs/mcts.md).
TEST_CASE("learned section times bring mcts-lqng's arrival error on the complex track down") {
  const std::string path = track_path("complex");
  const Track track = Track::load(path);
  const auto median_error = [&](const char* rate) {
    std::multimap<uint32_t, double> predicted;  // passage -> predicted race time
    std::vector<double> errors;
    drive(track, solo(path, "mcts-lqng", 3, {{"section_time_rate", rate}}),
          [&](const proto::WorldState& s, const proto::Plan* plan) {
            const auto& me = s.karts(0);
            for (auto it = predicted.begin(); it != predicted.end() && it->first <= me.passed();) {
              if (it->first == me.passed())  // states come every 20 ms: each passage is seen
                errors.push_back(std::abs(me.checkpoint_times(static_cast<int>(me.checkpoint())) - it->second));
              it = predicted.erase(it);
            }
            if (plan == nullptr) return;
            if (const proto::Waypoint* w = plan::waypoint_at(plan->waypoints(), me.passed() + 8))
              predicted.emplace(w->passed(), w->time());
          });
    REQUIRE(errors.size() > 100);
    std::sort(errors.begin(), errors.end());
    return errors[errors.size() / 2];
  };
  const double equations = median_error("0"), learned = median_error("0.35");
  MESSAGE("median |error|: equations " << equations << " s, learned " << learned << " s");
  CHECK(learned < 0.9 * equations);
}
