// The lane guard (agents/parts/lane_guard.h, worn through
// agents/controllers/lane_guard.h): the rule on kart states, and a kart in
// RaceSim pursuing the outermost lane on the 150 m straight of
// tracks/long-straight kept in its lane at a count of L - 1, untouched below.
#include <doctest/doctest.h>

#include <algorithm>
#include <set>
#include <string>

#include "agents/controller.h"
#include "agents/controllers/lane_guard.h"
#include "agents/controllers/pursuit.h"
#include "agents/parts/lane_guard.h"
#include "common/config.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

std::string long_straight() { return std::string(PITWALL_SOURCE_DIR) + "/tracks/long-straight.track"; }

proto::RaceConfig race(int limit) {
  proto::RaceConfig c;
  c.set_track(long_straight());
  c.set_laps(1);
  c.set_time_limit_s(60);
  c.set_mode(proto::MODE_LOCKSTEP);
  c.mutable_rules()->set_lane_change_limit(static_cast<uint32_t>(limit));
  auto* k = c.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller("lane-guard-test");
  return c;
}

// The lane with the largest offset (the left edge of the track).
int leftmost(const Track& track) {
  const auto& o = track.lane_offsets();
  return static_cast<int>(std::max_element(o.begin(), o.end()) - o.begin());
}

proto::KartState kart_at(const Track& track, int checkpoint, int lane, int count, double offset) {
  proto::KartState k;
  k.set_checkpoint(static_cast<uint32_t>(checkpoint));
  k.set_lane(static_cast<uint32_t>(lane));
  k.set_lane_changes(static_cast<uint32_t>(count));
  k.set_offset(offset);
  k.set_s(track.checkpoint(checkpoint).s + 5.0);
  return k;
}

// How a drifter drives: towards lane `to` (the leftmost when -1) at about
// `speed` m/s, aiming `ahead` metres down the track (only `into` metres past
// the edge of its grid lane when positive); from arc length `back` on (when
// positive) back towards its grid lane.
struct Drift {
  int to = -1;
  double speed = 10.0, ahead = 10.0, back = -1.0, into = 0.0;
  uint32_t from = 1;  // the passage it starts at
};

// After its first passage, drives across lane edges as `drift` says; before
// it, holds its lane.
class Drifter : public Tracker {
 public:
  Drifter(const Track& track, const proto::RaceConfig& config, Drift drift)
      : track_(track), config_(config), drift_(drift) {
    if (drift_.to < 0) drift_.to = leftmost(track);
  }
  Controls control(const proto::WorldState& state, const proto::Plan*) override {
    const auto& me = state.karts(0);
    if (grid_ < 0) grid_ = static_cast<int>(me.lane());
    const bool back = drift_.back > 0.0 && me.s() >= drift_.back;
    const int lane = me.passed() >= drift_.from && !back ? drift_.to : grid_;
    const Eigen::Vector2d target = track_.point(me.s() + drift_.ahead, aim(lane));
    last = Controls{pursuit::throttle_to(me.speed(), drift_.speed, 1.0),
                    pursuit::steer_to(me, target, config_.physics().min_turn_radius())};
    return last;
  }
  Controls last;

 private:
  double aim(int lane) const {
    if (lane == grid_ || !(drift_.into > 0.0)) return track_.lane_offset(lane);
    const double g = track_.lane_offset(grid_), n = track_.lane_offset(grid_ + (lane > grid_ ? 1 : -1));
    return 0.5 * (g + n) + (n > g ? drift_.into : -drift_.into);
  }
  const Track& track_;
  const proto::RaceConfig& config_;
  Drift drift_;
  int grid_ = -1;
};

// The plan in force: `lane` at the kart's next passage (its own lane when -1).
proto::Plan planned(const proto::KartState& me, const Track& track, int lane = -1) {
  proto::Plan p;
  p.set_kart(me.kart());
  auto* w = p.add_waypoints();
  w->set_passed(me.passed() + 1);
  w->set_checkpoint(static_cast<uint32_t>((static_cast<int>(me.checkpoint()) + 1) % track.num_checkpoints()));
  w->set_lane(lane < 0 ? me.lane() : static_cast<uint32_t>(lane));
  return p;
}

struct Run {
  std::set<int> lanes_on_straight;  // lanes at the passages of checkpoints 0-14
  bool untouched = true;            // the guarded command equalled the drifter's every time
  uint32_t illegal = 0;
};

struct Setup {
  int limit = 3;
  Drift drift{};
  int planned_lane = -1;  // the plan keeps the kart's lane when -1
  bool settle = false, commit = true;
  bool plan = true;  // without, the kart has no intended lane (as e2e)
};

// The drifter over the first straight, wearing the guard as `setup` says.
Run drive_first_straight(const Setup& setup) {
  const proto::RaceConfig config = race(setup.limit);
  const Track track = Track::load(config.track());
  google::protobuf::Map<std::string, std::string> values;
  values["lane_guard_settle"] = setup.settle ? "1" : "0";
  values["lane_guard_commit"] = setup.commit ? "1" : "0";
  const Params params(values, "lane-guard-test", {&kLaneGuardPart});
  ControllerContext ctx{track, config, config.karts(0), 0, params};
  auto drifter = std::make_unique<Drifter>(track, config, setup.drift);
  Drifter* inner = drifter.get();
  const std::unique_ptr<Tracker> guarded = wear_lane_guard(ctx, std::move(drifter));
  sim::RaceSim sim(track, config);
  proto::WorldState state;
  Run run;
  while (!sim.over()) {
    sim.fill_state(state);
    const auto& me = state.karts(0);
    if (me.passed() >= 15) break;
    if (me.passed() >= 1) run.lanes_on_straight.insert(static_cast<int>(me.lane()));
    const proto::Plan plan = planned(me, track, setup.planned_lane);
    const Controls c = guarded->control(state, setup.plan ? &plan : nullptr);
    run.untouched = run.untouched && c.throttle == inner->last.throttle && c.steer == inner->last.steer;
    sim.set_control(0, c);
    for (int t = 0; t < ticks_per_state(config) && !sim.over(); ++t) sim.step();
  }
  run.illegal = sim.results().karts(0).illegal_lane_changes();
  return run;
}

}  // namespace

TEST_CASE(
    "lane guard rule: held at L - 1 on a straight, free below, in curves and when changing, held for more lanes than "
    "changes left") {
  const Track track = Track::load(long_straight());  // L = 3; checkpoints 0-14 straight, 15-16 curve
  proto::RaceConfig config = race(3);
  google::protobuf::Map<std::string, std::string> values;
  const Params params(values, "test", {&kLaneGuardPart});
  const LaneGuard guard(track, config, params);
  const int z = 1;
  const double own = track.lane_offset(z);
  const double up_edge = 0.5 * (own + track.lane_offset(z + 1)), down_edge = 0.5 * (own + track.lane_offset(z - 1));
  const bool up_left = track.lane_offset(z + 1) > own;
  const double near_up = up_edge + (up_left ? -0.3 : 0.3), near_down = down_edge + (up_left ? 0.3 : -0.3);
  CHECK(guard.held_side(kart_at(track, 3, z, 2, near_up), z) == (up_left ? 1 : -1));
  CHECK(guard.held_side(kart_at(track, 3, z, 2, near_down), z) == (up_left ? -1 : 1));
  CHECK(guard.held_side(kart_at(track, 3, z, 2, own), z) == 0);          // at the lane centre
  CHECK(guard.held_side(kart_at(track, 3, z, 1, near_up), z) == 0);      // count below L - 1
  CHECK(guard.held_side(kart_at(track, 3, z, 2, near_up), z + 1) == 0);  // L - 1, a legal change meant
  CHECK(guard.held_side(kart_at(track, 3, z, 2, near_up), std::nullopt) == 0);
  CHECK(guard.held_side(kart_at(track, 3, z, 3, near_up), z + 1) != 0);  // at L every change is illegal
  CHECK(guard.held_side(kart_at(track, 3, z, 2, near_up), z + 2) != 0);  // two lanes with one change left
  CHECK(guard.held_side(kart_at(track, 3, z, 1, near_up), z + 2) == 0);  // two lanes, two changes left
  CHECK(guard.held_side(kart_at(track, 15, z, 3, near_up), z) == 0);     // curves are free
  CHECK(guard.held_side(kart_at(track, 14, z, 3, near_up), z) == 0);     // the next section is a curve
}

TEST_CASE("lane guard rule: a kart closing on the edge is held from the distance it covers in lane_guard_time") {
  const Track track = Track::load(long_straight());
  const proto::RaceConfig config = race(3);
  google::protobuf::Map<std::string, std::string> values;  // lane_guard 0.6 m, lane_guard_time 0.4 s
  const LaneGuard guard(track, config, Params(values, "test", {&kLaneGuardPart}));
  values["lane_guard_time"] = "0.0";
  const LaneGuard margin_only(track, config, Params(values, "test", {&kLaneGuardPart}));
  const int z = 1;
  const double own = track.lane_offset(z), other = track.lane_offset(z + 1);
  const double edge = 0.5 * (own + other), towards = other > own ? 1.0 : -1.0;
  // 1.0 m from the edge, 15 m/s at 0.3 rad across the centre line towards it:
  // it closes at 15 sin 0.3 = 4.43 m/s, so 0.6 + 0.4 * 4.43 = 2.37 m > 1.0 m.
  proto::KartState k = kart_at(track, 3, z, 2, edge - towards * 1.0);
  k.set_speed(15.0);
  k.set_heading(track.heading(k.s()) + towards * 0.3);
  CHECK(guard.held_side(k, z) == static_cast<int>(towards));
  CHECK(margin_only.held_side(k, z) == 0);  // 1.0 m > 0.6 m
  // Its lateral (body) velocity counts too: 3 m/s sideways, heading straight: 0.6 + 1.2 > 1.0.
  k.set_heading(track.heading(k.s()));
  k.set_lateral_speed(towards * 3.0);
  CHECK(guard.held_side(k, z) == static_cast<int>(towards));
  // Moving away from that edge at 4.43 m/s it is the other edge, 1.5 m away, that it closes on.
  k.set_lateral_speed(0.0);
  k.set_heading(track.heading(k.s()) - towards * 0.3);
  CHECK(guard.held_side(k, z) == -static_cast<int>(towards));
  CHECK(margin_only.held_side(k, z) == 0);
}

TEST_CASE("lane guard in RaceSim: kept in its lane at a count of L - 1, not touched below") {
  SUBCASE("L = 1: the count 0 at the straight's start is L - 1") {
    const Run run = drive_first_straight({.limit = 1});
    CHECK(run.lanes_on_straight.size() == 1);
    CHECK(run.illegal == 0);
    CHECK_FALSE(run.untouched);  // the guard acted
  }
  SUBCASE("L = 3: count 0 is below L - 1") {
    const Run run = drive_first_straight({.limit = 3});
    CHECK(run.untouched);
    CHECK(run.lanes_on_straight.size() > 1);  // the drifter crossed lane edges
  }
}

TEST_CASE("lane guard rule, lane_guard_settle: the change that uses up the limit is held at its lane's far edge") {
  const Track track = Track::load(long_straight());
  google::protobuf::Map<std::string, std::string> values;
  const LaneGuard by_default(track, race(1), Params(values, "test", {&kLaneGuardPart}));
  values["lane_guard_settle"] = "0";
  const LaneGuard plain(track, race(1), Params(values, "test", {&kLaneGuardPart}));
  values["lane_guard_settle"] = "1";
  const LaneGuard settle(track, race(1), Params(values, "test", {&kLaneGuardPart}));
  const LaneGuard settle_l2(track, race(2), Params(values, "test", {&kLaneGuardPart}));
  const int z = 0, i = 1;  // from lane 0 to lane 1, count 0: with L = 1 the change uses up the limit
  const double far_edge = 0.5 * (track.lane_offset(i) + track.lane_offset(i + 1));
  const double up = track.lane_offset(i + 1) > track.lane_offset(i) ? 1.0 : -1.0;
  const proto::KartState near_far = kart_at(track, 3, z, 0, far_edge - up * 0.3);  // 0.3 m short of it
  const LaneGuard::Hold h = settle.hold(near_far, i);
  CHECK(h.side == static_cast<int>(up));
  CHECK(h.lane == i);                                  // steered back to lane 1's centre, not lane 0's
  CHECK(plain.held_side(near_far, i) == 0);            // without settle: a legal change, free
  CHECK(by_default.held_side(near_far, i) == h.side);  // settle is the default
  CHECK(settle_l2.held_side(near_far, i) == 0);        // L = 2: one change of two, free
  CHECK(settle.hold(near_far, z).lane == i);           // meaning to keep lane 0: held where it is (lane_guard_commit)
  values["lane_guard_commit"] = "0";
  CHECK(LaneGuard(track, race(1), Params(values, "test", {&kLaneGuardPart})).hold(near_far, z).lane == z);
  CHECK(settle.held_side(kart_at(track, 3, z, 0, track.lane_offset(i)), i) == 0);  // at lane 1's centre
  CHECK(settle.held_side(kart_at(track, 15, z, 0, far_edge - up * 0.3), i) == 0);  // curves are free
}

TEST_CASE("lane guard in RaceSim, lane_guard_settle: a kart sent one lane over with L = 1 stops there") {
  // From the grid lane 2 a drifter at 15 m/s heads for lane 0, aiming 6 m
  // ahead; the plan asks for lane 1 only, the one change L = 1 allows.
  const Track track = Track::load(long_straight());
  REQUIRE(sim::grid_positions(track, race(1))[0].offset == track.lane_offset(2));
  const Drift steep{0, 15.0, 6.0};
  // Held only once it is in lane 1 at the limit, it is crossing too fast to
  // turn back and runs on into lane 0: an illegal change.
  const Run plain = drive_first_straight({.limit = 1, .drift = steep, .planned_lane = 1, .settle = false});
  CHECK(plain.illegal == 1);
  CHECK(plain.lanes_on_straight.count(0) == 1);
  // Settled, the far edge of lane 1 is held (steering to lane 1's centre)
  // from the start of the change: it reaches lane 1 and goes no farther.
  const Run settled = drive_first_straight({.limit = 1, .drift = steep, .planned_lane = 1, .settle = true});
  CHECK(settled.illegal == 0);
  CHECK(settled.lanes_on_straight == std::set<int>{1, 2});
  CHECK_FALSE(settled.untouched);
}

TEST_CASE("lane guard rule, lane_guard_commit: out of its lane at L - 1, held there unless back by the passage") {
  const Track track = Track::load(long_straight());  // lanes 2.5 m apart, checkpoints 10 m apart
  google::protobuf::Map<std::string, std::string> values;
  const LaneGuard commit(track, race(1), Params(values, "test", {&kLaneGuardPart}));  // the default
  values["lane_guard_commit"] = "0";
  const LaneGuard plain(track, race(1), Params(values, "test", {&kLaneGuardPart}));
  const int z = 1, c = 2;  // counted in lane 1 at count 0 = L - 1, 0.5 m into lane 2
  const double edge = 0.5 * (track.lane_offset(z) + track.lane_offset(c));
  const double up = track.lane_offset(c) > track.lane_offset(z) ? 1.0 : -1.0;
  // 5 m after checkpoint 3, 15 m/s, coming back at 15 sin 0.2 = 2.98 m/s:
  // 5 m to the passage is 1/3 s, so it passes 0.99 - 0.5 = 0.49 m inside lane 1.
  proto::KartState k = kart_at(track, 3, z, 0, edge + up * 0.5);
  k.set_speed(15.0);
  k.set_heading(track.heading(k.s()) - up * 0.2);
  REQUIRE(commit.offset_at_passage(k) == doctest::Approx(edge - up * (15.0 * std::sin(0.2) / 3.0 - 0.5)));
  // 0.49 m < lane_guard 0.6 m to spare: held in lane 2, on the side of lane 1.
  LaneGuard::Hold h = commit.hold(k, std::nullopt);
  CHECK(h.lane == c);
  CHECK(h.side == -static_cast<int>(up));
  CHECK(commit.hold(k, z).lane == c);                      // meaning to keep lane 1: the same
  CHECK(plain.held_side(k, std::nullopt) == 0);            // without it, free
  CHECK(plain.hold(k, z).lane == z);                       // or steered back to lane 1
  CHECK(commit.held_side(k, c) == plain.held_side(k, c));  // meaning lane 2 (settling): as before
  // 0.2 m into lane 2, the same rate: 0.79 m inside lane 1 at the passage, back with room: free.
  k.set_offset(edge + up * 0.2);
  CHECK(commit.held_side(k, std::nullopt) == 0);
  // Below L - 1 (L = 2, count 0) nothing is held.
  values["lane_guard_commit"] = "1";
  const LaneGuard l2(track, race(2), Params(values, "test", {&kLaneGuardPart}));
  k.set_offset(edge + up * 0.5);
  CHECK(l2.held_side(k, std::nullopt) == 0);
}

TEST_CASE("lane guard in RaceSim, lane_guard_commit: a kart without an intended lane dipping across at L - 1 stays") {
  // From the 6th passage a drifter at up to 20 m/s aims 0.8 m past the edge
  // of its grid lane 2 into lane 1, and from s = 72 m (just across, moving
  // away, 8 m before the passage) back; no plan, as e2e.
  const Drift dip{1, 20.0, 10.0, 72.0, 0.8, 6};
  const Run plain = drive_first_straight({.limit = 1, .drift = dip, .settle = true, .commit = false, .plan = false});
  CHECK(plain.lanes_on_straight == std::set<int>{2});  // back before the passage: counted in lane 2
  CHECK(plain.untouched);
  const Run held = drive_first_straight({.limit = 1, .drift = dip, .settle = true, .commit = true, .plan = false});
  CHECK(held.lanes_on_straight == std::set<int>{1, 2});  // held in lane 1: counted there, and kept
  CHECK(held.illegal == 0);
  CHECK_FALSE(held.untouched);
}
