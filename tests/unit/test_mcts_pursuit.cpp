// mcts-pursuit end to end: the planner's team behaviour on a hand-made
// scenario, and headless races (RaceSim, planner called in-process on the
// lockstep schedule) against lane followers.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "agents/controller.h"
#include "common/config.h"
#include "agents/racing_game/planner.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

Track load(const char* name) { return Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/" + name + ".track"); }

struct RaceOutcome {
  proto::Results results;
  int plans = 0;  // made for karts still racing
  int plans_with_waypoints = 0;
  // The paper's tracking metrics at checkpoint passages of planned karts:
  // max(|offset - planned lane offset| - 1.3, 0) and |v - planned v|.
  double lane_distance_sum = 0.0, speed_diff_sum = 0.0;
  int passages = 0;
};

// Kart i's planner at a planning tick: the plan in force moves on, a new
// one is pending (counted while the kart races).
void plan_step(Controller& c, const proto::WorldState& state, int i, std::optional<proto::Plan>& pending,
               std::optional<proto::Plan>& in_force, RaceOutcome& out) {
  in_force = pending;
  pending = c.planner->plan(state);
  pending->set_tick(state.tick());
  if (state.karts(i).finished()) return;
  ++out.plans;
  if (pending->waypoints_size() > 0) ++out.plans_with_waypoints;
}

// A checkpoint passage against the waypoint in force for it: lane distance
// beyond 1.3 m and speed difference.
void score_passage(const Track& track, const proto::KartState& me, const proto::Plan& in_force, RaceOutcome& out) {
  for (const auto& w : in_force.waypoints())
    if (w.passed() == me.passed()) {
      out.lane_distance_sum +=
          std::max(std::abs(me.offset() - track.lane_offset(static_cast<int>(w.lane()))) - 1.3, 0.0);
      out.speed_diff_sum += std::abs(me.speed() - w.speed());
      ++out.passages;
    }
}

// Lockstep as agents/control_loop.h: the planner plans from the state of
// ticks 0, P, 2P, ... and that plan is in force from T + P; trackers run at
// the state rate.
RaceOutcome drive(const Track& track, const proto::RaceConfig& config) {
  sim::RaceSim sim(track, config);
  std::vector<Controller> controllers;
  for (int i = 0; i < sim.num_karts(); ++i) controllers.push_back(make_controller(track, config, i));
  const int per_state = ticks_per_state(config);
  const auto period = static_cast<uint64_t>(std::lround(config.timing().physics_hz() / config.timing().planner_hz()));
  std::vector<std::optional<proto::Plan>> pending(controllers.size()), in_force(controllers.size());
  RaceOutcome out;
  proto::WorldState state;
  std::vector<uint32_t> passed(controllers.size(), 0);
  while (!sim.over()) {
    sim.fill_state(state);
    for (size_t i = 0; i < controllers.size(); ++i) {
      auto& c = controllers[i];
      const auto& me = state.karts(static_cast<int>(i));
      if (c.planner && state.tick() % period == 0)
        plan_step(c, state, static_cast<int>(i), pending[i], in_force[i], out);
      if (c.planner && me.passed() != passed[i] && in_force[i] && !me.finished())
        score_passage(track, me, *in_force[i], out);
      passed[i] = me.passed();
      const Controls cmd = c.tracker->control(state, in_force[i] ? &*in_force[i] : nullptr);
      sim.set_control(static_cast<int>(i), Controls{cmd.throttle, cmd.steer});
    }
    for (int t = 0; t < per_state && !sim.over(); ++t) sim.step();
  }
  out.results = sim.results();
  return out;
}

void set_param(proto::KartConfig* kart, const std::string& key, const std::string& value) {
  kart->mutable_params()->insert({key, value});
}

proto::RaceConfig two_v_two(const std::string& track, int laps, const std::string& iterations) {
  proto::RaceConfig c;
  c.set_track(track);
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(150);
  c.set_mode(proto::MODE_LOCKSTEP);
  c.mutable_timing()->set_planner_hz(2.0);
  for (int i = 0; i < 4; ++i) {
    auto* k = c.add_karts();
    k->set_id(static_cast<uint32_t>(i + 1));
    k->set_team(static_cast<uint32_t>(i % 2 + 1));
    k->set_controller(i % 2 == 0 ? "mcts-pursuit" : "lane-follower");
    if (i % 2 == 0) set_param(k, "iterations", iterations);
    if (i == 3) set_param(k, "lane", "0");
  }
  return c;
}

}  // namespace

// The team scenario (oval, checkpoint 2, a straight; L = 3):
//   ego  E (team 1) lane 1, 12.2 m/s, passed checkpoint 2 at 5.00 s, l = 0;
//   opp  O (team 2) lane 0, 11.2 m/s, passed at 5.03 s, l = 0 (free to change);
//   mate T (team 1) lane 1, 14.2 m/s, passed at 5.06 s, l = 3 = L: it cannot
//        leave lane 1 before the next curve. T is the fastest, close behind O.
// zeta = 0: E drives on at speed (arriving at checkpoint 3 first, at
//   0.70-0.74 s); O slots into lane 1 right behind it and T, stuck in its lane
//   behind them (the collision window rules out lane 1 at their times), has to
//   brake to the lowest band (6.5 m/s): own time first, the teammate ignored.
// zeta = 0.75: E brakes to the lowest band (6.5 m/s, arriving at 0.85 s) and
//   yields lane 1 to T, which goes through first at full speed (0.73 s) while
//   O stays in lane 0: E gives up about 0.13 s so that its faster teammate
//   gets ahead of the opponent. (Checked over seeds 1-5 at 100k iterations
//   with the library directly, any lane step: the same first move every time
//   for each zeta; the test runs the controller, max_lane_step 1, one seed.)
TEST_CASE(
    "team play: with zeta = 0.75 the ego yields its lane to the faster, lane-locked teammate; with zeta = 0 it does "
    "not") {
  const Track track = load("oval");
  const int tau = track.num_checkpoints();
  struct Spec {
    int lane;
    double speed, time;
    int team, l;
  };
  const Spec specs[] = {{1, 12.2, 5.00, 1, 0}, {0, 11.2, 5.03, 2, 0}, {1, 14.2, 5.06, 1, 3}};
  proto::WorldState state;
  state.set_tick(600);
  state.set_time(5.2);
  for (int i = 0; i < 3; ++i) {
    auto* k = state.add_karts();
    k->set_kart(static_cast<uint32_t>(i + 1));
    k->set_team(static_cast<uint32_t>(specs[i].team));
    k->set_checkpoint(2);
    k->set_passed(2);
    k->set_s(track.checkpoint(2).s + 1.0);
    k->set_offset(track.lane_offset(specs[i].lane));
    k->set_lane(static_cast<uint32_t>(specs[i].lane));
    k->set_lane_changes(static_cast<uint32_t>(specs[i].l));
    k->set_on_straight(true);
    k->set_speed(specs[i].speed);
    k->set_wear(0.25);
    for (int c = 0; c < tau; ++c) k->add_checkpoint_times(c == 2 ? specs[i].time : -1.0);
  }
  auto plan_with = [&](const std::string& zeta) {
    proto::RaceConfig c;
    c.set_track(track.name());
    c.set_mode(proto::MODE_LOCKSTEP);
    for (int i = 0; i < 3; ++i) {
      auto* k = c.add_karts();
      k->set_id(static_cast<uint32_t>(i + 1));
      k->set_team(static_cast<uint32_t>(specs[i].team));
      k->set_controller(i == 0 ? "mcts-pursuit" : "lane-follower");
    }
    set_param(c.mutable_karts(0), "zeta", zeta);
    set_param(c.mutable_karts(0), "iterations", "100000");
    set_param(c.mutable_karts(0), "lane_change_reserve", "0");
    // The paper's game: no hysteresis charge, full grip and brake, no entry limit.
    set_param(c.mutable_karts(0), "lane_change_margin_s", "0");
    set_param(c.mutable_karts(0), "entry_limit", "0");
    set_param(c.mutable_karts(0), "plan_grip_margin", "1");
    set_param(c.mutable_karts(0), "plan_brake_margin", "1");
    Controller ctl = make_controller(track, c, 0);
    return ctl.planner->plan(state);
  };
  const proto::Plan selfish = plan_with("0");
  const proto::Plan team = plan_with("0.75");
  REQUIRE(selfish.waypoints_size() == 8);
  REQUIRE(team.waypoints_size() == 8);
  REQUIRE(selfish.others_size() == 2);
  REQUIRE(team.others_size() == 2);
  const auto& mate_selfish = selfish.others(1);  // kart 3 (T)
  const auto& mate_team = team.others(1);
  REQUIRE(mate_team.kart() == 3);
  REQUIRE(mate_team.waypoints_size() > 0);
  // Both plans start at checkpoint 3 in lane 1.
  CHECK(selfish.waypoints(0).checkpoint() == 3);
  CHECK(selfish.waypoints(0).passed() == 3);
  CHECK(team.waypoints(0).lane() == 1);
  // zeta = 0: the ego goes on at speed and reaches checkpoint 3 before T, which is held to 6.5 m/s.
  CHECK(selfish.waypoints(0).speed() > 10.0);
  CHECK(selfish.waypoints(0).time() < mate_selfish.waypoints(0).time());
  CHECK(mate_selfish.waypoints(0).speed() == doctest::Approx(6.5));
  // zeta = 0.75: the ego brakes to 6.5 m/s and T passes at full speed first.
  CHECK(team.waypoints(0).speed() == doctest::Approx(6.5));
  CHECK(mate_team.waypoints(0).lane() == 1);
  CHECK(mate_team.waypoints(0).speed() > 13.0);
  CHECK(mate_team.waypoints(0).time() < team.waypoints(0).time());
  // The positions are the lane centres at the checkpoints.
  const Eigen::Vector2d p = track.point(track.checkpoint(3).s, track.lane_offset(1));
  CHECK(team.waypoints(0).x() == doctest::Approx(p.x()));
  CHECK(team.waypoints(0).y() == doctest::Approx(p.y()));
  CHECK(team.waypoints(0).time() == doctest::Approx(5.85));
}

TEST_CASE("headless 2v2 on the oval: 2 mcts-pursuit vs 2 lane-follower, all four classified") {
  const Track track = load("oval");
  const auto config = two_v_two(track.name(), 2, "20000");
  const RaceOutcome r = drive(track, config);
  REQUIRE(r.results.karts_size() == 4);
  std::printf(
      "  %d plans (%d with waypoints); at %d planned checkpoints: lane distance %.3f m, speed difference %.3f m/s\n",
      r.plans, r.plans_with_waypoints, r.passages, r.lane_distance_sum / std::max(r.passages, 1),
      r.speed_diff_sum / std::max(r.passages, 1));
  CHECK(r.plans > 50);
  CHECK(r.plans_with_waypoints == r.plans);
  CHECK(r.passages > 50);  // the trackers reach planned checkpoints
  for (const auto& k : r.results.karts()) {
    CAPTURE(k.kart());
    std::printf(
        "  kart %u: finished %d time %.2f s, collisions at fault %u, illegal lane changes %u, track limits %u\n",
        k.kart(), k.finished(), k.finish_time(), k.collisions_at_fault(), k.illegal_lane_changes(), k.track_limits());
    CHECK(k.finished());
  }
}

TEST_CASE("configs/race-2v2-mcts.race: one lap of the complex track headless, all four classified") {
  proto::RaceConfig config = load_race_config(std::string(PITWALL_SOURCE_DIR) + "/configs/race-2v2-mcts.race");
  CHECK(config.mode() == proto::MODE_LOCKSTEP);
  CHECK(config.transport().domain() == 21);
  CHECK(config.karts(0).controller() == "mcts-pursuit");
  CHECK(config.karts(1).controller() == "lane-follower");
  const Track track = Track::load(config.track());
  config.set_laps(1);  // the full 3 laps are the lead's DDS run
  const RaceOutcome r = drive(track, config);
  REQUIRE(r.results.karts_size() == 4);
  std::printf("  complex, 1 lap: %d plans; lane distance %.3f m, speed difference %.3f m/s at %d planned checkpoints\n",
              r.plans, r.lane_distance_sum / std::max(r.passages, 1), r.speed_diff_sum / std::max(r.passages, 1),
              r.passages);
  for (const auto& k : r.results.karts()) {
    CAPTURE(k.kart());
    std::printf(
        "  kart %u: finished %d time %.2f s, collisions at fault %u, illegal lane changes %u, track limits %u\n",
        k.kart(), k.finished(), k.finish_time(), k.collisions_at_fault(), k.illegal_lane_changes(), k.track_limits());
    CHECK(k.finished());
  }
}
