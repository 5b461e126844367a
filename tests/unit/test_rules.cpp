// The paper's rule functions: "behind" with a margin, the required gap
// s0 / s1, the recent-lane-change counter l and the lane-change limit L.
#include <doctest/doctest.h>

#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/rules.h"

using namespace pitwall;

TEST_CASE("behind: j ahead of i by more than the margin") {
  CHECK(behind(0.0, 10.0, 1.0));        // 10 - 0 = 10 > 1
  CHECK(behind(0.0, 1.01, 1.0));        // 1.01 > 1
  CHECK_FALSE(behind(0.0, 1.0, 1.0));   // exactly the margin: not behind (strict)
  CHECK_FALSE(behind(0.0, 0.5, 1.0));   // side by side within the margin
  CHECK_FALSE(behind(10.0, 0.0, 1.0));  // i is ahead
  CHECK_FALSE(behind(5.0, 5.0, 0.0));   // level, zero margin
  CHECK(behind(5.0, 5.1, 0.0));
  // Neither of two side-by-side karts is behind the other; of two apart, exactly one.
  CHECK_FALSE(behind(3.0, 3.4, 0.5));
  CHECK_FALSE(behind(3.4, 3.0, 0.5));
  CHECK(behind(3.0, 4.0, 0.5) != behind(4.0, 3.0, 0.5));
}

TEST_CASE("required_gap: s1 when behind, s0 otherwise") {
  const double s0 = 2.0, s1 = 5.0, m = 1.0;
  CHECK(required_gap(0.0, 10.0, m, s0, s1) == 5.0);  // i behind j -> s1
  CHECK(required_gap(10.0, 0.0, m, s0, s1) == 2.0);  // i ahead -> s0
  CHECK(required_gap(0.0, 0.8, m, s0, s1) == 2.0);   // within the margin -> s0
  CHECK(required_gap(0.8, 0.0, m, s0, s1) == 2.0);
  CHECK(required_gap(0.0, 1.5, m, s0, s1) == 5.0);
}

TEST_CASE("race_progress: laps * length + s") {
  const Track t = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  const double L = 160.0 + 40.0 * std::numbers::pi;
  CHECK(race_progress(t, 0, 5.0) == doctest::Approx(5.0));
  CHECK(race_progress(t, 2, 5.0) == doctest::Approx(2 * L + 5.0));
  // A kart 1 m past the line on lap 1 is behind one 2 m before the line on lap 1? No:
  // progress L + 1 vs. L - 2 + L... the one on lap 1 at s = 1 is ahead of lap 0 at s = L - 2.
  CHECK(behind(race_progress(t, 0, L - 2.0), race_progress(t, 1, 1.0), 1.0));  // (L+1)-(L-2) = 3 > 1
}

TEST_CASE("next_lane_changes: +1, keep, reset") {
  // Same section type, lane changed: +1 (straight and curve alike).
  CHECK(next_lane_changes(0, true, true, 1, 2) == 1);
  CHECK(next_lane_changes(2, true, true, 3, 0) == 3);
  CHECK(next_lane_changes(1, false, false, 0, 3) == 2);
  // Same lane: kept (not reset, unlike the equation's literal "0 otherwise").
  CHECK(next_lane_changes(2, true, true, 1, 1) == 2);
  CHECK(next_lane_changes(4, false, false, 2, 2) == 4);
  CHECK(next_lane_changes(0, true, true, 0, 0) == 0);
  // Section type changes: reset to 0, whether or not the lane changes.
  CHECK(next_lane_changes(3, true, false, 1, 2) == 0);
  CHECK(next_lane_changes(3, true, false, 1, 1) == 0);
  CHECK(next_lane_changes(5, false, true, 0, 3) == 0);
  CHECK(next_lane_changes(5, false, true, 2, 2) == 0);
}

TEST_CASE("lane_changes_legal: limit L on straights, curves free") {
  CHECK(lane_changes_legal(0, true, 3));
  CHECK(lane_changes_legal(3, true, 3));        // L changes allowed
  CHECK_FALSE(lane_changes_legal(4, true, 3));  // L + 1 is not
  CHECK(lane_changes_legal(4, false, 3));       // on a curve anything goes
  CHECK(lane_changes_legal(100, false, 3));
  CHECK(lane_changes_legal(4, true, 4));  // complex track, L = 4
  CHECK_FALSE(lane_changes_legal(5, true, 4));
}

TEST_CASE("lane-change counter along the oval's checkpoints") {
  const Track t = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  // Lane chosen at checkpoints 0..9: straight 0-5, curve 6-7, straight 8-9.
  const std::vector<int> lanes = {0, 1, 2, 2, 3, 2, 1, 0, 0, 1};
  // l:  start 0; cp1 +1 = 1; cp2 +1 = 2; cp3 keep 2; cp4 +1 = 3; cp5 +1 = 4 (illegal on a
  // straight with L = 3); cp6 enters the curve: reset 0; cp7 curve, changed: 1;
  // cp8 back on a straight: reset 0; cp9 changed: 1.
  const std::vector<int> expected = {0, 1, 2, 2, 3, 4, 0, 1, 0, 1};
  const std::vector<bool> legal = {true, true, true, true, true, false, true, true, true, true};
  int l = 0;
  for (size_t k = 1; k < lanes.size(); ++k) {
    CAPTURE(k);
    const int kk = static_cast<int>(k);
    l = next_lane_changes(l, t.is_straight(kk - 1), t.is_straight(kk), lanes[k - 1], lanes[k]);
    CHECK(l == expected[k]);
    CHECK(lane_changes_legal(l, t.is_straight(kk), t.lane_change_limit()) == legal[k]);
  }
}

TEST_CASE("at_fault: eq. gen_coll_avoid, the follower responsible") {
  proto::Rules r;  // defaults: s0 0.05 m, s1 0.3 m, behind margin 0.5 m
  // b leads a by 2 m (> 0.5): a is behind and must keep s1 = 0.3; b is never at fault.
  CHECK(at_fault(2.0, 0.2, r).a);  // 0.2 < 0.3
  CHECK_FALSE(at_fault(2.0, 0.2, r).b);
  CHECK_FALSE(at_fault(2.0, 0.3, r).a);  // exactly s1: kept
  // a leads b by 2 m: b is behind.
  CHECK(at_fault(-2.0, 0.2, r).b);
  CHECK_FALSE(at_fault(-2.0, 0.2, r).a);
  // Side by side (|ds| = 0.4 <= 0.5): both must keep s0 = 0.05.
  CHECK_FALSE(at_fault(0.4, 0.2, r).a);  // 0.2 >= 0.05: neither
  CHECK_FALSE(at_fault(0.4, 0.2, r).b);
  CHECK(at_fault(0.4, 0.04, r).a);
  CHECK(at_fault(-0.4, 0.04, r).b);
  CHECK(at_fault(0.5, 0.0, r).a);  // ds exactly the margin: not behind, both
  CHECK(at_fault(0.5, 0.0, r).b);
  // The required gaps are required_gap's: s1 for the one behind, s0 otherwise.
  r.set_s0(1.0);
  r.set_s1(4.0);
  r.set_behind_margin(0.0);
  CHECK(at_fault(0.1, 3.9, r).a == (3.9 < required_gap(0.0, 0.1, 0.0, 1.0, 4.0)));
  CHECK(at_fault(0.0, 0.9, r).a);  // level: s0 = 1 > 0.9
  CHECK_FALSE(at_fault(0.0, 1.0, r).b);
}

TEST_CASE("lane_change_limit: the race's rule, else the track's") {
  const Track oval = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  proto::RaceConfig c;
  CHECK(lane_change_limit(oval, c) == 3);  // the authors' L = 3 on the oval
  c.mutable_rules()->set_lane_change_limit(1);
  CHECK(lane_change_limit(oval, c) == 1);
  c.mutable_rules()->set_lane_change_limit(0);  // set to 0 is a limit of 0, not "unset"
  CHECK(lane_change_limit(oval, c) == 0);
}

TEST_CASE("illegal_lane_change: an (L+1)-th change on a straight, once") {
  // L = 3: the 4th change on a straight is illegal (l grew 3 -> 4).
  CHECK(illegal_lane_change(3, 4, true, 3));
  CHECK_FALSE(illegal_lane_change(2, 3, true, 3));   // the 3rd is allowed
  CHECK_FALSE(illegal_lane_change(4, 4, true, 3));   // kept lane: not charged again
  CHECK(illegal_lane_change(4, 5, true, 3));         // each further change counts
  CHECK_FALSE(illegal_lane_change(3, 4, false, 3));  // curves are free
  CHECK_FALSE(illegal_lane_change(5, 0, true, 3));   // a reset is never a change
  // The oval's counter above: cp5 takes l from 3 to 4 on a straight.
  CHECK(illegal_lane_change(3, 4, true, 3) == !lane_changes_legal(4, true, 3));
}

TEST_CASE("illegal_changes_per_lap: a path's changes beyond L on a straight, a lap") {
  const Track t = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  // Lane 0 everywhere but checkpoints 1-4 of the first straight (0-5), which
  // step through lanes 1, 2, 3, 2: changes at cp1..cp4 (l = 1..4) and back to
  // lane 0 at cp5 (l = 5); the curve from cp6 resets the count.
  std::vector<double> offsets(static_cast<size_t>(t.num_checkpoints()), t.lane_offset(0));
  const int lanes[] = {1, 2, 3, 2};
  for (int k = 1; k <= 4; ++k) offsets[static_cast<size_t>(k)] = t.lane_offset(lanes[k - 1]);
  CHECK(illegal_changes_per_lap(t, offsets, 5) == 0);
  CHECK(illegal_changes_per_lap(t, offsets, 3) == 2);  // cp4 (4th) and cp5 (5th)
  CHECK(illegal_changes_per_lap(t, offsets, 2) == 3);  // cp3, cp4, cp5
  CHECK(illegal_changes_per_lap(t, offsets, 0) == 5);
  // One lane all the way round: none, whatever L.
  CHECK(illegal_changes_per_lap(t, std::vector<double>(offsets.size(), t.lane_offset(2)), 0) == 0);
  CHECK_THROWS_AS(illegal_changes_per_lap(t, {0.0, 1.0}, 3), std::invalid_argument);
}
