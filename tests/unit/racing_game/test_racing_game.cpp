// The discrete racing game: every equation of the paper's high-level planner
// section against hand-computed numbers, the rules, the turn order, the
// team objective and the construction from a WorldState.
//
// Numbers: a = 7 m/s^2, b = 16 m/s^2, v_max = 15 m/s, a_max = 2 g = 19.62,
// a_min = 0.5 g = 4.905 (the default Physics). Oval: checkpoints 0-5 are
// 10 m straights, 6 and 7 are 45-degree curves with lane radii 23.5, 21.25,
// 18.75, 16.5 (lanes 0-3, offsets -3.5, -1.25, 1.25, 3.5), L = 3. Complex:
// checkpoint 9 a 10 m straight, 10 a tight 90-degree curve, lane radii 2.5,
// 4.75, 7.25, 9.5.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "agents/mcts/conformance.h"
#include "agents/racing_game/from_state.h"
#include "agents/racing_game/game.h"
#include "agents/racing_game/planner.h"
#include "common/raceline.h"

using namespace pitwall;
using namespace pitwall::racing;

namespace {

const double kPi = std::acos(-1.0);

Track load(const char* name) { return Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/" + name + ".track"); }

proto::RaceConfig config_for(const Track& track, int laps = 3) {
  proto::RaceConfig c;
  c.set_track(track.name());
  c.set_laps(static_cast<uint32_t>(laps));
  return c;
}

struct KartSpec {
  int checkpoint = 0;
  int lap = 0;
  int lane = 1;
  int lane_changes = 0;
  double speed = 10.0;
  double wear = 0.25;
  double passage_time = 0.0;  // race time of the passage of `checkpoint`
  int team = 1;
};

proto::WorldState world(const Track& track, const std::vector<KartSpec>& karts) {
  proto::WorldState w;
  w.set_tick(1000);
  w.set_time(10.0);
  const int tau = track.num_checkpoints();
  for (size_t i = 0; i < karts.size(); ++i) {
    const KartSpec& k = karts[i];
    auto* s = w.add_karts();
    s->set_kart(static_cast<uint32_t>(i + 1));
    s->set_team(static_cast<uint32_t>(k.team));
    s->set_checkpoint(static_cast<uint32_t>(k.checkpoint));
    s->set_lap(static_cast<uint32_t>(k.lap));
    s->set_passed(static_cast<uint32_t>(k.lap * tau + k.checkpoint));
    s->set_s(track.checkpoint(k.checkpoint).s + 1.0);
    s->set_offset(track.lane_offset(k.lane));
    s->set_lane(static_cast<uint32_t>(k.lane));
    s->set_lane_changes(static_cast<uint32_t>(k.lane_changes));
    s->set_on_straight(track.is_straight(k.checkpoint));
    s->set_speed(k.speed);
    s->set_wear(k.wear);
    for (int c = 0; c < tau; ++c) s->add_checkpoint_times(c == k.checkpoint ? k.passage_time : -1.0);
  }
  return w;
}

int action(const RacingGame& g, int lane, double band_speed) {
  for (int b = 0; b < g.model().bands; ++b)
    if (std::abs(g.model().band_speed(b) - band_speed) < 1e-9) return lane * g.model().bands + b;
  FAIL("no band at " << band_speed);
  return -1;
}

}  // namespace

TEST_CASE("distance: straight sqrt(w^2 + upsilon^2), curve (r_k + r_k+1)/2 theta") {
  const Track oval = load("oval");
  // Straight, lane 1 -> 2: sqrt(2.5^2 + 10^2) = 10.307764.
  CHECK(section_distance(oval, 0, 1, 2) == doctest::Approx(10.307764064));
  // Straight, lane 0 -> 3: sqrt(7^2 + 10^2) = 12.206556.
  CHECK(section_distance(oval, 0, 0, 3) == doctest::Approx(12.206555616));
  CHECK(section_distance(oval, 0, 2, 2) == doctest::Approx(10.0));
  // Curve 6, lane 3 -> 0: (16.5 + 23.5)/2 * pi/4 = 15.707963; 3 -> 3: 16.5 pi/4 = 12.959070.
  CHECK(section_distance(oval, 6, 3, 0) == doctest::Approx(15.707963268));
  CHECK(section_distance(oval, 6, 3, 3) == doctest::Approx(12.959069696));
  // Both radii from the section's own lane radii; a right-hand curve (complex
  // 10, angle -pi/2) uses |theta|: lane 3 -> 3: 9.5 pi/2 = 14.922565.
  const Track complex = load("complex");
  CHECK(section_distance(complex, 10, 3, 3) == doctest::Approx(14.922565105));
  CHECK(section_distance(complex, 10, 0, 1) == doctest::Approx((2.5 + 4.75) / 2 * kPi / 2));
}

TEST_CASE("v* = min(sqrt((a_max - (a_max - a_min) e) r), v_max), v_max on straights") {
  const double amax = 19.62, amin = 4.905;
  // r = 5: e = 0 -> sqrt(19.62 * 5) = 9.904544; e = 0.5 -> sqrt(12.2625 * 5) = 7.830230; e = 1 -> sqrt(4.905 * 5)
  // = 4.952272.
  CHECK(v_star(false, 5.0, 0.0, amax, amin, 15.0) == doctest::Approx(9.904544412));
  CHECK(v_star(false, 5.0, 0.5, amax, amin, 15.0) == doctest::Approx(7.830229882));
  CHECK(v_star(false, 5.0, 1.0, amax, amin, 15.0) == doctest::Approx(4.952272206));
  // Large radius: capped at v_max. Straight: v_max whatever the wear.
  CHECK(v_star(false, 16.5, 0.25, amax, amin, 15.0) == doctest::Approx(15.0));
  CHECK(v_star(true, 0.0, 1.0, amax, amin, 15.0) == doctest::Approx(15.0));
}

TEST_CASE("time update: the three cases of eq. time_update and the ruled-out ones") {
  const double a = 7.0, b = 16.0;
  SUBCASE("case 1: accelerate to v*, cruise, brake") {
    // d = 30, v0 = 10, v1 = 12, v* = 15: accel 125/14 = 8.928571 m, brake
    // 81/32 = 2.53125 m, cruise (30 - 11.459821)/15 = 1.236012 s;
    // dt = 5/7 + 3/16 + 1.236012 = 2.137798 s.
    const TimeUpdate t = time_update(30.0, 10.0, 12.0, 15.0, a, b);
    CHECK(t.kind == TimeCase::Cruise);
    CHECK(t.dt == doctest::Approx(2.137797619));
  }
  SUBCASE("case 2: brake to v* (below v0), cruise, brake") {
    // d = 20, v0 = 14, v* = 10, v1 = 8: brake 96/32 = 3 m then 36/32 = 1.125 m,
    // cruise 15.875/10 = 1.5875 s; dt = 4/16 + 2/16 + 1.5875 = 1.9625 s.
    const TimeUpdate t = time_update(20.0, 14.0, 8.0, 10.0, a, b);
    CHECK(t.kind == TimeCase::BrakeCruise);
    CHECK(t.dt == doctest::Approx(1.9625));
    // d = 5: cruise 0.875/10 s; dt = 0.25 + 0.125 + 0.0875 = 0.4625 s.
    CHECK(time_update(5.0, 14.0, 8.0, 10.0, a, b).dt == doctest::Approx(0.4625));
  }
  SUBCASE("case 3: no room to reach v*: peak speed") {
    // d = 10, v0 = 10, v1 = 12, v* = 15: 8.93 + 2.53 > 10, so
    // v_peak = sqrt((2*10*7*16 + 16*100 + 7*144)/23) = sqrt(4848/23) = 14.518354;
    // dt = 4.518354/7 + 2.518354/16 = 0.802876 s.
    const TimeUpdate t = time_update(10.0, 10.0, 12.0, 15.0, a, b);
    CHECK(t.kind == TimeCase::Peak);
    CHECK(t.dt == doctest::Approx(0.802876309));
  }
  SUBCASE("ruled out: target above v*") {
    CHECK(time_update(30.0, 10.0, 12.5, 12.3, a, b).kind == TimeCase::AboveVStar);
    CHECK_FALSE(time_update(30.0, 10.0, 12.5, 12.3, a, b).legal());
  }
  SUBCASE("ruled out: the speed change does not fit in d") {
    // Accelerating 6.5 -> 14.5 needs (210.25 - 42.25)/14 = 12 m > 10 m.
    CHECK(time_update(10.0, 6.5, 14.5, 15.0, a, b).kind == TimeCase::CannotReach);
    CHECK(time_update(12.0, 6.5, 14.5, 15.0, a, b).legal());
    // Braking 14 -> 8 needs (196 - 64)/32 = 4.125 m > 4 m.
    CHECK(time_update(4.0, 14.0, 8.0, 10.0, a, b).kind == TimeCase::CannotReach);
    // The paper's fourth case (v* < v0 and no room) is the same condition:
    // (v0^2 - v*^2)/2b + (v*^2 - v1^2)/2b = (v0^2 - v1^2)/2b, so once the
    // braking check passes, case 2 always has a non-negative cruise.
    CHECK(time_update(4.125, 14.0, 8.0, 10.0, a, b).kind == TimeCase::BrakeCruise);
    CHECK(time_update(4.125, 14.0, 8.0, 10.0, a, b).dt == doctest::Approx(0.375));
  }
}

TEST_CASE("tyre wear: straight d L_straight, curve 2 d L_curve v^2 / (r_k + r_k+1)") {
  // Straight 1 -> 2 on the oval: 10.307764 * 1e-5 = 1.0307764e-4.
  CHECK(wear_update(true, 10.307764064, 12.5, 0, 0, 1e-5, 1e-5) == doctest::Approx(1.0307764e-4));
  // Curve, lane 3 -> 3 (r = 16.5): 2 * 12.959070 * 1e-5 * 12.5^2 / 33 = 1.2271846e-3,
  // the authors' 0.01 * v^2 / r * d * 0.001 with r the mean radius.
  CHECK(wear_update(false, 12.959069696, 12.5, 16.5, 16.5, 1e-5, 1e-5) == doctest::Approx(1.2271846e-3));
  CHECK(wear_update(false, 12.959069696, 12.5, 16.5, 16.5, 1e-5, 1e-5) ==
        doctest::Approx(0.01 * 12.5 * 12.5 / 16.5 * 12.959069696 * 0.001));
}

TEST_CASE("the game applies the equations: time in centiseconds, wear x 10000") {
  const Track oval = load("oval");
  const auto cfg = config_for(oval);
  SUBCASE("straight, lane change, peak case") {
    // Ego at checkpoint 0, lane 1, 10.2 m/s -> band [10, 11) = 10.5; action
    // lane 2 at 12.5: d = 10.307764; accel (225 - 110.25)/14 = 8.196 and brake
    // (225 - 156.25)/32 = 2.148 exceed d: peak sqrt((2*10.307764*112 +
    // 16*110.25 + 7*156.25)/23) = 14.987950; dt = 4.487950/7 + 2.487950/16 = 0.796633 s -> 80 cs.
    RacingGame g = make_game(world(oval, {{.checkpoint = 0, .lane = 1, .speed = 10.2, .wear = 0.25}}), oval, cfg, 0);
    CHECK(g.player(0).speed_cms == 1050);
    CHECK(g.player(0).wear == 2500);
    const double d = std::sqrt(2.5 * 2.5 + 100.0);
    const double peak = std::sqrt((2 * d * 112 + 16 * 110.25 + 7 * 156.25) / 23);
    const double dt = (peak - 10.5) / 7 + (peak - 12.5) / 16;
    const Outcome o = g.evaluate(0, action(g, 2, 12.5));
    REQUIRE(o.legal());
    CHECK(o.time_case == TimeCase::Peak);
    CHECK(o.dt == doctest::Approx(dt));
    CHECK(o.dt == doctest::Approx(0.796632682));
    CHECK(o.next.time_cs == 80);
    CHECK(o.next.lane == 2);
    CHECK(o.next.lane_changes == 1);
    CHECK(o.next.speed_cms == 1250);
    CHECK(o.next.wear == 2501);  // 2500 + round(1.03)
    CHECK(o.next.step == 1);
  }
  SUBCASE("curve: v* with wear rules out fast bands; case 1 time; curve wear") {
    // Complex checkpoint 10, lane 3 (r = 9.5). Wear 0.25: v* = sqrt(15.94125 * 9.5) = 12.306172:
    // band 12.5 ruled out, 11.5 legal. d = 9.5 pi/2 = 14.922565, v0 = v1 = 11.5:
    // accel and brake 0.80617 m/s; dt = 0.80617/7 + 0.80617/16 + (14.922565 - 1.37086 - 0.59975)/12.306172
    // = 1.218031 s -> 122 cs. Wear: 2 * 14.922565 * 1e-5 * 11.5^2 / 19 = 2.0774e-3 -> 21.
    const Track complex = load("complex");
    const auto ccfg = config_for(complex);
    RacingGame g =
        make_game(world(complex, {{.checkpoint = 10, .lane = 3, .speed = 11.7, .wear = 0.25}}), complex, ccfg, 0);
    CHECK(g.evaluate(0, action(g, 3, 12.5)).verdict == Verdict::AboveVStar);
    const Outcome o = g.evaluate(0, action(g, 3, 11.5));
    REQUIRE(o.legal());
    CHECK(o.time_case == TimeCase::Cruise);
    CHECK(o.dt == doctest::Approx(1.218030841));
    CHECK(o.next.time_cs == 122);
    CHECK(o.wear_delta == doctest::Approx(2 * 14.922565105 * 1e-5 * 11.5 * 11.5 / 19.0));
    CHECK(o.next.wear == 2500 + 21);
    // Wear 0.75: v* = sqrt(8.58375 * 9.5) = 9.030262: 9.5 ruled out, 8.5 legal
    // (v0 = 11.5 brakes: case 2).
    RacingGame worn =
        make_game(world(complex, {{.checkpoint = 10, .lane = 3, .speed = 11.7, .wear = 0.75}}), complex, ccfg, 0);
    CHECK(worn.evaluate(0, action(worn, 3, 9.5)).verdict == Verdict::AboveVStar);
    const Outcome w = worn.evaluate(0, action(worn, 3, 8.5));
    REQUIRE(w.legal());
    CHECK(w.time_case == TimeCase::BrakeCruise);
    const double vs = std::sqrt((19.62 - 14.715 * 0.75) * 9.5);
    const double d = 9.5 * kPi / 2;
    CHECK(w.dt == doctest::Approx((11.5 - vs) / 16 + (vs - 8.5) / 16 +
                                  (d - (11.5 * 11.5 - vs * vs) / 32 - (vs * vs - 8.5 * 8.5) / 32) / vs));
  }
  SUBCASE("a speed change impossible within d is ruled out") {
    // Checkpoint 0, lane 1 -> 1 (d = 10) from 6.5 to 14.5: needs 12 m.
    RacingGame g = make_game(world(oval, {{.checkpoint = 0, .lane = 1, .speed = 6.7}}), oval, cfg, 0);
    CHECK(g.evaluate(0, action(g, 1, 14.5)).verdict == Verdict::CannotReach);
    CHECK(g.evaluate(0, action(g, 1, 13.5)).legal());  // (182.25 - 42.25)/14 = 10 m: just fits
  }
  SUBCASE("the measured speed seeds the start, not the lowest band") {
    RacingGame g = make_game(world(oval, {{.checkpoint = 0, .speed = 14.2}}), oval, cfg, 0);
    CHECK(g.player(0).speed_cms == 1450);
    RacingGame slow = make_game(world(oval, {{.checkpoint = 0, .speed = 2.37}}), oval, cfg, 0);
    CHECK(slow.player(0).speed_cms == 237);  // below the bands: the measured speed
  }
}

TEST_CASE("the ego's learned section correction adds to its own time only, floored at a tenth") {
  // The first case above: ego at checkpoint 0, lane 1, 10.2 m/s, to lane 2
  // at 12.5 takes 0.796633 s by the equations. Section 0's correction
  // +0.2 s: 0.996633 s -> 100 cs. Another kart in the same place
  // keeps the equations' time. A correction of -0.75 s: a tenth of
  // 0.796633 = 0.079663 s -> 8 cs.
  const Track oval = load("oval");
  const auto cfg = config_for(oval);
  const proto::WorldState w = world(oval, {{.checkpoint = 0, .lane = 1, .speed = 10.2, .team = 1},
                                           {.checkpoint = 0, .lane = 1, .speed = 10.2, .team = 2}});
  const auto with = [&](double correction) {
    EgoStart start;
    start.correction_s.assign(static_cast<size_t>(oval.num_checkpoints()), 0.0);
    start.correction_s[0] = correction;
    return make_game(w, oval, cfg, 0, {}, nullptr, start);
  };
  const RacingGame g = with(0.2);
  CHECK(g.model().section(0).ego_correction_s == 0.2);
  const Outcome ego = g.evaluate(0, action(g, 2, 12.5));
  REQUIRE(ego.legal());
  CHECK(ego.dt == doctest::Approx(0.796632682 + 0.2));
  CHECK(ego.next.time_cs == 100);
  const Outcome other = g.evaluate(1, action(g, 2, 12.5));
  REQUIRE(other.legal());
  CHECK(other.dt == doctest::Approx(0.796632682));
  const Outcome floored = with(-0.75).evaluate(0, action(g, 2, 12.5));
  CHECK(floored.dt == doctest::Approx(0.0796632682));
  CHECK(floored.next.time_cs == 8);
}

TEST_CASE("bands: 1 m/s gives 36 actions, 2 m/s gives 20") {
  const Track oval = load("oval");
  const auto w = world(oval, {{}});
  RacingGame g1 = make_game(w, oval, config_for(oval), 0);
  CHECK(g1.model().bands == 9);
  CHECK(g1.model().actions == 36);
  CHECK(g1.model().band_speed(0) == doctest::Approx(6.5));
  CHECK(g1.model().band_speed(8) == doctest::Approx(14.5));
  GameParams p;
  p.band_width = 2.0;
  RacingGame g2 = make_game(w, oval, config_for(oval), 0, p);
  CHECK(g2.model().actions == 20);
  CHECK(g2.model().band_speed(4) == doctest::Approx(14.5));  // [14, 15]
}

TEST_CASE("lane-change rule: the (L+1)-th change on a straight is never legal, curves reset the count") {
  const Track oval = load("oval");
  const auto cfg = config_for(oval);
  SUBCASE("with l = L on a straight, changing lane is ruled out at every speed, keeping it is not") {
    RacingGame g =
        make_game(world(oval, {{.checkpoint = 1, .lane = 1, .lane_changes = 3, .speed = 10.2}}), oval, cfg, 0);
    for (int b = 0; b < g.model().bands; ++b) {
      for (int lane : {0, 2, 3}) CHECK(g.evaluate(0, lane * g.model().bands + b).verdict == Verdict::LaneChangeLimit);
    }
    CHECK(g.evaluate(0, action(g, 1, 10.5)).legal());
    RacingGame two =
        make_game(world(oval, {{.checkpoint = 1, .lane = 1, .lane_changes = 2, .speed = 10.2}}), oval, cfg, 0);
    CHECK(two.evaluate(0, action(two, 2, 10.5)).legal());
    CHECK(two.evaluate(0, action(two, 2, 10.5)).next.lane_changes == 3);
  }
  SUBCASE("a reserve of 1 plans with at most L - 1 changes") {
    GameParams p;
    p.lane_change_reserve = 1;
    RacingGame g =
        make_game(world(oval, {{.checkpoint = 1, .lane = 1, .lane_changes = 2, .speed = 10.2}}), oval, cfg, 0, p);
    CHECK(g.model().lane_limit == 2);
    CHECK(g.evaluate(0, action(g, 2, 10.5)).verdict == Verdict::LaneChangeLimit);
    CHECK(g.evaluate(0, action(g, 1, 10.5)).legal());
  }
  SUBCASE("max_lane_step 1 allows one lane sideways per section") {
    GameParams p;
    p.max_lane_step = 1;
    RacingGame g = make_game(world(oval, {{.checkpoint = 1, .lane = 1, .speed = 10.2}}), oval, cfg, 0, p);
    CHECK(g.evaluate(0, action(g, 3, 10.5)).verdict == Verdict::LaneChangeLimit);
    CHECK(g.evaluate(0, action(g, 2, 10.5)).legal());
    CHECK(g.evaluate(0, action(g, 0, 10.5)).legal());
  }
  SUBCASE("playing three changes down a straight leaves no fourth") {
    RacingGame g = make_game(world(oval, {{.checkpoint = 0, .lane = 0, .speed = 10.2}}), oval, cfg, 0);
    for (int lane : {1, 2, 3}) {
      g.apply(action(g, lane, 10.5));
      CHECK(g.player(0).lane == lane);
    }
    CHECK(g.player(0).lane_changes == 3);
    int32_t buf[RacingGame::kMaxActions];
    const int n = g.legal_actions(buf);
    REQUIRE(n > 0);
    for (int i = 0; i < n; ++i) CHECK(g.lane_of(buf[i]) == 3);
  }
  SUBCASE("entering a curve resets the count, so the change is legal") {
    // Checkpoint 5 -> 6: straight to curve, l = 0 after the passage.
    RacingGame g =
        make_game(world(oval, {{.checkpoint = 5, .lane = 1, .lane_changes = 3, .speed = 10.2}}), oval, cfg, 0);
    const Outcome o = g.evaluate(0, action(g, 2, 10.5));
    REQUIRE(o.legal());
    CHECK(o.next.lane_changes == 0);
    // On the curve (6 -> 7) changes count but are free; curve -> straight (7 -> 8) resets again.
    RacingGame c =
        make_game(world(oval, {{.checkpoint = 6, .lane = 1, .lane_changes = 3, .speed = 10.2}}), oval, cfg, 0);
    CHECK(c.evaluate(0, action(c, 2, 10.5)).legal());
    CHECK(c.evaluate(0, action(c, 2, 10.5)).next.lane_changes == 4);
    RacingGame e =
        make_game(world(oval, {{.checkpoint = 7, .lane = 1, .lane_changes = 4, .speed = 10.2}}), oval, cfg, 0);
    CHECK(e.evaluate(0, action(e, 2, 10.5)).legal());
    CHECK(e.evaluate(0, action(e, 2, 10.5)).next.lane_changes == 0);
  }
}

// The reserve is for the plan's own changes: a kart staying on the racing
// line may make the line's own lane crossings up to the race's L (the
// fixed-line twin makes them legally), never the (L+1)-th.
TEST_CASE("lane-change reserve: staying on the racing line counts against L, joining it against L - reserve") {
  const Track oval = load("oval");
  const auto cfg = config_for(oval);
  const RacingLine line = load_racing_line(racing_line_path(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track"));
  // A straight section over which the line itself moves to another lane.
  int k = -1;
  for (int c = 0; c < oval.num_checkpoints() && k < 0; ++c)
    if (oval.is_straight(c) && oval.is_straight(c + 1) &&
        oval.lane_at(line.offset_at(oval.checkpoint(c).s)) != oval.lane_at(line.offset_at(oval.checkpoint(c + 1).s)))
      k = c;
  REQUIRE(k >= 0);
  const int lane = oval.lane_at(line.offset_at(oval.checkpoint(k).s));
  GameParams p;
  p.lane_change_reserve = 1;
  const auto at = [&](int changes, int choice) {
    const proto::WorldState w = world(oval, {{.checkpoint = k, .lane = lane, .lane_changes = changes, .speed = 10.2}});
    return make_game(w, oval, cfg, 0, p, &line, EgoStart{choice, {}, {}});
  };
  RacingGame on = at(2, oval.num_lanes());
  REQUIRE(on.model().racing_line == oval.num_lanes());
  CHECK(on.model().lane_limit == 2);
  const Outcome stay = on.evaluate(0, action(on, on.model().racing_line, 10.5));
  REQUIRE(stay.legal());
  CHECK(stay.next.lane_changes == 3);
  // From the lane the same move is the plan's own third change: ruled out.
  RacingGame from_lane = at(2, lane);
  CHECK(from_lane.evaluate(0, action(from_lane, from_lane.model().racing_line, 10.5)).verdict ==
        Verdict::LaneChangeLimit);
  // At L the line's next crossing would be the (L+1)-th: ruled out too.
  RacingGame full = at(3, oval.num_lanes());
  CHECK(full.evaluate(0, action(full, full.model().racing_line, 10.5)).verdict == Verdict::LaneChangeLimit);
}

TEST_CASE("collision window: a lane taken at the checkpoint within 0.1 s is ruled out") {
  const Track oval = load("oval");
  const auto cfg = config_for(oval);
  // Ego at checkpoint 1 (passed at 5.00 s), lane 1, 10.5; lane 1 at 10.5 over
  // 10 m: peak sqrt((2240 + 23 * 110.25)/23) = 14.409764, dt = 2 * ... =
  // 3.909764/7 + 3.909764/16 = 0.802898 s -> arrives at 80 cs.
  // Opponent already at checkpoint 2 in lane 1, passed at 5.85 s (85 cs): |80 - 85| < 10.
  auto w = world(oval, {{.checkpoint = 1, .lane = 1, .speed = 10.2, .passage_time = 5.0, .team = 1},
                        {.checkpoint = 2, .lane = 1, .speed = 10.2, .passage_time = 5.85, .team = 2}});
  RacingGame g = make_game(w, oval, cfg, 0);
  REQUIRE(g.num_players() == 2);
  CHECK(g.player(1).time_cs == 85);
  CHECK(g.current_player() == 0);  // the ego is a checkpoint behind: it moves first
  const Outcome o = g.evaluate(0, action(g, 1, 10.5));
  CHECK(o.verdict == Verdict::Collision);
  CHECK(g.evaluate(0, action(g, 2, 10.5)).legal());  // another lane
  // Passed at 5.95 s (95 cs): 15 cs apart, legal; and with a 0.2 s window ruled out again.
  w.mutable_karts(1)->set_checkpoint_times(2, 5.95);
  RacingGame later = make_game(w, oval, cfg, 0);
  CHECK(later.evaluate(0, action(later, 1, 10.5)).legal());
  CHECK(later.evaluate(0, action(later, 1, 10.5)).next.time_cs == 80);
  GameParams wide;
  wide.collision_window_s = 0.2;
  RacingGame strict = make_game(w, oval, cfg, 0, wide);
  CHECK(strict.evaluate(0, action(strict, 1, 10.5)).verdict == Verdict::Collision);
}

TEST_CASE("team objective: signs and magnitudes for zeta = 0 and 0.75, teams of 1, 2 and 3") {
  const double t4[] = {10, 11, 12, 13};
  SUBCASE("teams of 1 (zeta irrelevant)") {
    const int teams[] = {1, 2, 3, 4};
    // 10 - (11 + 12 + 13)/3 = -2; 13 - (10 + 11 + 12)/3 = +2.
    for (double zeta : {0.0, 0.75}) {
      CHECK(team_score(0, t4, teams, 4, zeta) == doctest::Approx(-2.0));
      CHECK(team_score(3, t4, teams, 4, zeta) == doctest::Approx(2.0));
      double sum = 0;
      for (int i = 0; i < 4; ++i) sum += team_score(i, t4, teams, 4, zeta);
      CHECK(sum == doctest::Approx(0.0));  // each player's sums start afresh
    }
  }
  SUBCASE("teams of 2") {
    const int teams[] = {1, 2, 1, 2};
    // zeta 0: 10 - (11 + 13)/2 = -2; 12 - 12 = 0.
    CHECK(team_score(0, t4, teams, 4, 0.0) == doctest::Approx(-2.0));
    CHECK(team_score(2, t4, teams, 4, 0.0) == doctest::Approx(0.0));
    // zeta 0.75: 10 + 0.75*12 - 1.75*(11 + 13)/2 = -2; 11 + 0.75*13 - 1.75*(10 + 12)/2 = +1.5.
    CHECK(team_score(0, t4, teams, 4, 0.75) == doctest::Approx(-2.0));
    CHECK(team_score(1, t4, teams, 4, 0.75) == doctest::Approx(1.5));
    // 12 + 0.75*10 - 1.75*12 = -1.5: the slower teammate's score also counts the faster one.
    CHECK(team_score(2, t4, teams, 4, 0.75) == doctest::Approx(-1.5));
  }
  SUBCASE("teams of 3") {
    const int teams[] = {1, 1, 1, 2};
    // zeta 0.75: 10 + 0.75*(11 + 12) - (1 + 1.5)*13 = -5.25; the lone kart: 13 - (10 + 11 + 12)/3 = 2.
    CHECK(team_score(0, t4, teams, 4, 0.75) == doctest::Approx(-5.25));
    CHECK(team_score(3, t4, teams, 4, 0.75) == doctest::Approx(2.0));
    CHECK(team_score(0, t4, teams, 4, 0.0) == doctest::Approx(-3.0));
    const double t6[] = {10, 11, 12, 13, 14, 15};
    const int teams6[] = {1, 1, 1, 2, 2, 2};
    // 10 + 0.75*23 - 2.5*(13 + 14 + 15)/3 = -7.75.
    CHECK(team_score(0, t6, teams6, 6, 0.75) == doctest::Approx(-7.75));
    // Equal times: every score is 0 (the weights balance).
    const double same[] = {12, 12, 12, 12, 12, 12};
    for (int i = 0; i < 6; ++i) CHECK(team_score(i, same, teams6, 6, 0.75) == doctest::Approx(0.0));
  }
  SUBCASE("no opponents: the last term is 0") {
    const int teams[] = {1, 1};
    const double t[] = {10, 12};
    CHECK(team_score(0, t, teams, 2, 0.75) == doctest::Approx(19.0));
  }
}

TEST_CASE("terminal returns are the negated objective over (1 + zeta(|mu|-1)) time_scale, in floating point") {
  const Track oval = load("oval");
  auto w = world(oval, {{.checkpoint = 1, .lane = 0, .speed = 12.0, .passage_time = 5.0, .team = 1},
                        {.checkpoint = 1, .lane = 1, .speed = 12.0, .passage_time = 5.13, .team = 2},
                        {.checkpoint = 1, .lane = 2, .speed = 12.0, .passage_time = 5.27, .team = 1},
                        {.checkpoint = 1, .lane = 3, .speed = 12.0, .passage_time = 5.41, .team = 2}});
  GameParams p;
  p.horizon = 3;
  RacingGame g = make_game(w, oval, config_for(oval), 0, p);
  REQUIRE(g.num_players() == 4);
  while (!g.terminal()) g.apply(continuation_action(g));
  double times[4];
  int teams[4] = {1, 2, 1, 2};
  for (int i = 0; i < 4; ++i) {
    CHECK(g.player(i).step == 3);
    times[i] = g.player(i).time_cs / 100.0;
  }
  double r[4];
  g.returns(r);
  for (int i = 0; i < 4; ++i) {
    CAPTURE(i);
    CHECK(r[i] == doctest::Approx(-team_score(i, times, teams, 4, 0.75) / 1.75));
  }
  // The start offsets (13, 27, 41 cs) carry through: equal choices keep the order.
  CHECK(r[0] > 0.0);
  CHECK(r[0] > r[2]);
  CHECK(r[1] > r[3]);
}

TEST_CASE("turn order: by checkpoint, then earliest time, then higher speed, then index") {
  const Track oval = load("oval");
  const auto cfg = config_for(oval);
  // Kart 2 a checkpoint behind moves first.
  auto w = world(oval, {{.checkpoint = 2, .lane = 0, .speed = 12.0, .passage_time = 5.0},
                        {.checkpoint = 1, .lane = 1, .speed = 12.0, .passage_time = 4.5, .team = 2},
                        {.checkpoint = 3, .lane = 2, .speed = 12.0, .passage_time = 5.6, .team = 2}});
  RacingGame g = make_game(w, oval, cfg, 0);
  REQUIRE(g.num_players() == 3);
  CHECK(g.player(1).step == -1);
  CHECK(g.player(1).time_cs == -50);
  CHECK(g.player(2).step == 1);
  CHECK(g.player(2).time_cs == 60);
  CHECK(g.model().first_step == -1);
  CHECK(g.current_player() == 1);
  g.apply(action(g, 1, 12.5));
  // Now 0 and 1 are both at step 0: the earlier time moves first.
  CHECK(g.player(1).step == 0);
  CHECK(g.current_player() == (g.player(1).time_cs < 0 ? 1 : 0));
  // Same checkpoint and time: the faster, then the lower index.
  auto tie = world(oval, {{.checkpoint = 2, .lane = 0, .speed = 10.2, .passage_time = 5.0},
                          {.checkpoint = 2, .lane = 1, .speed = 12.2, .passage_time = 5.0, .team = 2},
                          {.checkpoint = 2, .lane = 2, .speed = 12.2, .passage_time = 5.0, .team = 2}});
  RacingGame t = make_game(tie, oval, cfg, 0);
  CHECK(t.current_player() == 1);
}

TEST_CASE("make_game: others within one checkpoint, horizon, finish line, initial states") {
  const Track oval = load("oval");
  const auto cfg = config_for(oval, 1);
  auto w =
      world(oval, {{.checkpoint = 3, .lane = 2, .lane_changes = 1, .speed = 12.3, .wear = 0.3, .passage_time = 5.0},
                   {.checkpoint = 4, .lane = 1, .speed = 4.0, .passage_time = 5.4, .team = 2},
                   {.checkpoint = 6, .lane = 1, .speed = 12.0, .passage_time = 5.9, .team = 2},
                   {.checkpoint = 2, .lane = 3, .speed = 13.0, .passage_time = 4.5, .team = 1}});
  RacingGame g = make_game(w, oval, cfg, 0);
  REQUIRE(g.num_players() == 3);  // kart 3 is 3 checkpoints ahead: not in the game
  CHECK(g.model().kart[0] == 0);
  CHECK(g.model().kart[1] == 1);
  CHECK(g.model().kart[2] == 3);
  CHECK(g.model().team[2] == 1);
  CHECK(g.model().final_step == 8);
  CHECK(g.player(0).speed_cms == 1250);
  CHECK(g.player(0).wear == 3000);
  CHECK(g.player(0).lane == 2);
  CHECK(g.player(0).lane_changes == 1);
  CHECK(g.player(1).speed_cms == 400);
  CHECK(g.player(1).time_cs == 40);
  CHECK(g.player(2).time_cs == -50);
  CHECK(g.model().time0 == doctest::Approx(5.0));
  // Near the finish (1 lap, 24 checkpoints) the horizon stops at the line.
  auto end = world(oval, {{.checkpoint = 20, .lane = 1, .speed = 12.0, .passage_time = 60.0}});
  CHECK(make_game(end, oval, cfg, 0).model().final_step == 4);
  // A radius limit drops kart 1 (gap 10 m) when set to 5 m.
  GameParams p;
  p.others_radius_m = 5.0;
  CHECK(make_game(w, oval, cfg, 0, p).num_players() == 1);
}

TEST_CASE("fallback: when the rules leave no action, play goes on at the lowest band") {
  // Complex checkpoint 10 lane 0 (r = 2.5) with worn tyres: v* = sqrt(4.905 * 2.5) = 3.50 < 6.5: no band fits.
  const Track complex = load("complex");
  RacingGame g = make_game(world(complex, {{.checkpoint = 10, .lane = 0, .speed = 6.0, .wear = 1.0}}), complex,
                           config_for(complex), 0);
  for (int a = 0; a < g.model().actions; ++a) CHECK_FALSE(g.evaluate(0, a).legal());
  int32_t buf[RacingGame::kMaxActions];
  const int n = g.legal_actions(buf);
  CHECK(n == 4);  // every lane (curve: free), lowest band
  const Outcome f = g.fallback(0, buf[0]);
  const double vs = std::sqrt(4.905 * 2.5);
  CHECK(f.next.speed_cms == static_cast<int>(std::lround(vs * 100)));
  CHECK(f.dt == doctest::Approx(2.5 * kPi / 2 / vs));
  g.apply(buf[0]);
  CHECK(g.player(0).step == 1);
}

TEST_CASE("random_action is uniform over the legal actions") {
  const Track oval = load("oval");
  RacingGame g = make_game(world(oval, {{.checkpoint = 1, .lane = 1, .lane_changes = 3, .speed = 10.2}}), oval,
                           config_for(oval), 0);
  int32_t buf[RacingGame::kMaxActions];
  const int n = g.legal_actions(buf);
  REQUIRE(n > 1);
  REQUIRE(n < g.model().actions);
  mcts::Rng rng(3);
  std::vector<int> count(static_cast<size_t>(g.model().actions), 0);
  const int draws = 2000 * n;
  for (int i = 0; i < draws; ++i) ++count[static_cast<size_t>(g.random_action(rng, buf))];
  int legal_total = 0;
  for (int i = 0; i < n; ++i) {
    CHECK(std::abs(count[static_cast<size_t>(buf[i])] - 2000) < 250);  // 5.6 sigma
    legal_total += count[static_cast<size_t>(buf[i])];
  }
  CHECK(legal_total == draws);
}

TEST_CASE("the racing game conforms to mcts::Game (random simulation, as any game must)") {
  const Track oval = load("oval"), complex = load("complex");
  const std::vector<std::pair<const Track*, std::vector<KartSpec>>> starts = {
      {&oval, {{.checkpoint = 0, .lane = 1, .speed = 10.0}}},
      {&oval,
       {{.checkpoint = 2, .lane = 1, .lane_changes = 2, .speed = 12.0},
        {.checkpoint = 2, .lane = 2, .speed = 11.0, .passage_time = 0.1, .team = 2}}},
      {&complex,
       {{.checkpoint = 9, .lane = 0, .speed = 14.0},
        {.checkpoint = 9, .lane = 1, .speed = 13.0, .passage_time = 0.2},
        {.checkpoint = 8, .lane = 2, .speed = 12.0, .passage_time = 0.1, .team = 2},
        {.checkpoint = 9, .lane = 3, .speed = 6.0, .passage_time = 0.3, .team = 2}}},
      {&complex, {{.checkpoint = 40, .lap = 2, .lane = 3, .speed = 15.0, .wear = 0.9}}},
  };
  uint64_t seed = 1;
  // Not a structured binding: CAPTURE's lambda cannot capture one before
  // clang 16 (clang-tidy 14 refuses the file).
  for (const auto& start : starts) {
    const Track& track = *start.first;
    const std::vector<KartSpec>& karts = start.second;
    for (int ego = 0; ego < static_cast<int>(karts.size()); ++ego) {
      const RacingGame g = make_game(world(track, karts), track, config_for(track), ego);
      const auto violations = mcts::conformance_violations(g, 100, seed++);
      CAPTURE(track.name());
      CAPTURE(ego);
      CHECK(violations.empty());
      for (const auto& v : violations) MESSAGE(v);
    }
  }
}
