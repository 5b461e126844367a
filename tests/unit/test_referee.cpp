// Referee scenarios driven by hand-made observations on a small in-test track.
//
// Track "stadium": start (0, 0) heading +x; straight 60 m (6 checkpoints, 10 m
// apart), left arc radius 20 m over 180 deg split into 6 curve checkpoints
// (30 deg = 10.472 m each), straight 60 m (6 checkpoints), the same arc back
// to the start. 24 checkpoints: 0-5 straight at s = 0..50, 6-11 curve from
// s = 60, 12-17 straight from s = 60 + 20 pi = 122.83, 18-23 curve from
// s = 182.83. Length L = 120 + 40 pi = 245.66 m. Width 10 m, lanes at
// -3.5, -1.25, 1.25, 3.5 (ids 0-3), L (lane-change limit) = 3.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include "server/referee.h"

using namespace pitwall;
using namespace pitwall::sim;
using Kind = proto::Event::Kind;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kLen = 120.0 + 40.0 * kPi;  // 245.66 m
constexpr double kLane[4] = {-3.5, -1.25, 1.25, 3.5};

proto::Track stadium_spec() {
  proto::Track spec;
  spec.set_name("stadium");
  spec.set_width(10.0);
  for (double o : kLane) spec.add_lane_offsets(o);
  spec.set_lane_change_limit(3);
  for (int half = 0; half < 2; ++half) {
    spec.add_segments()->mutable_straight()->set_length(60.0);
    auto* arc = spec.add_segments()->mutable_arc();
    arc->set_radius(20.0);
    arc->set_angle_deg(180.0);
    arc->set_checkpoints(6);
  }
  return spec;
}

const Track& stadium() {
  static const Track track = Track::from_proto(stadium_spec());
  return track;
}

proto::RaceConfig make_config(int n, int laps, std::vector<uint32_t> teams = {}) {
  proto::RaceConfig c;
  c.set_track("stadium.track");
  c.set_name("test-race");
  c.set_seed(7);
  c.set_laps(static_cast<uint32_t>(laps));
  for (int i = 0; i < n; ++i) {
    auto* k = c.add_karts();
    k->set_id(static_cast<uint32_t>(10 + i));
    k->set_team(teams.empty() ? 1u : teams[static_cast<size_t>(i)]);
    k->set_controller("test");
  }
  return c;
}

double wrap(double s) { return s - std::floor(s / kLen) * kLen; }

struct Harness {
  Harness(proto::RaceConfig c, const std::vector<std::pair<double, double>>& start)
      : config(std::move(c)), ref(stadium(), config, to_points(start)) {}

  static std::vector<TrackPoint> to_points(const std::vector<std::pair<double, double>>& so) {
    std::vector<TrackPoint> out;
    for (auto [s, o] : so) out.push_back(TrackPoint{wrap(s), o, 0.0});
    return out;
  }

  // Observe every kart at (s, offset) at time t (s may exceed a lap or be negative).
  void at(double t, const std::vector<std::pair<double, double>>& so, std::vector<KartGap> gaps = {},
          std::vector<int> walls = {}) {
    obs.karts.assign(so.size(), KartDynamics{});
    for (size_t i = 0; i < so.size(); ++i) obs.karts[i].position = stadium().point(wrap(so[i].first), so[i].second);
    obs.gaps = std::move(gaps);
    obs.wall_contacts = std::move(walls);
    obs.kart_contacts.clear();
    ref.observe(++tick, t, obs, events);
  }

  std::vector<proto::Event> of(Kind kind, std::optional<uint32_t> kart = std::nullopt) const {
    std::vector<proto::Event> out;
    for (const auto& e : events)
      if (e.kind() == kind && (!kart || e.kart() == *kart)) out.push_back(e);
    return out;
  }
  size_t count(Kind kind, std::optional<uint32_t> kart = std::nullopt) const { return of(kind, kart).size(); }

  proto::RaceConfig config;
  Referee ref;
  StepObservation obs;
  std::vector<proto::Event> events;
  uint64_t tick = 0;
};

}  // namespace

TEST_CASE("track used by these tests has the expected layout") {
  const Track& t = stadium();
  REQUIRE(t.num_checkpoints() == 24);
  CHECK(t.length() == doctest::Approx(kLen));
  CHECK(t.is_straight(0));
  CHECK(t.is_straight(5));
  CHECK_FALSE(t.is_straight(6));
  CHECK_FALSE(t.is_straight(11));
  CHECK(t.is_straight(12));
  CHECK(t.checkpoint(12).s == doctest::Approx(60.0 + 20.0 * kPi));
}

TEST_CASE("initial state") {
  // Kart 10 at s = 15 (past checkpoint 1 at s = 10) in lane 3; kart 11 on the first curve (cp 6 at s = 60).
  Harness h(make_config(2, 3), {{15.0, 3.5}, {65.0, -1.25}});
  const auto& a = h.ref.kart(0);
  CHECK(a.checkpoint == 1);
  CHECK(a.passed == 0);
  CHECK(a.lap == 0);
  CHECK(a.lane == 3);
  CHECK(a.lane_changes == 0);
  CHECK(a.on_straight);
  CHECK(a.progress == doctest::Approx(15.0));
  REQUIRE(a.checkpoint_times.size() == 24);
  CHECK(a.checkpoint_times[1] == 0.0);
  CHECK(a.checkpoint_times[0] == -1.0);
  CHECK(a.checkpoint_times[2] == -1.0);
  const auto& b = h.ref.kart(1);
  CHECK(b.checkpoint == 6);
  CHECK_FALSE(b.on_straight);
  CHECK(b.lane == 1);
  CHECK(h.ref.lane_change_limit() == 3);
  CHECK_FALSE(h.ref.race_over());
  CHECK_THROWS(Referee(stadium(), make_config(2, 3), {TrackPoint{}}));
}

TEST_CASE("scenario 1: checkpoint passage, interpolated times, laps, reversing") {
  SUBCASE("forward passage and laps") {
    Harness h(make_config(1, 2), {{0.0, -1.25}});
    // 10 m/s, observations every 0.3 s: s = 3, 6, 9, 12. Checkpoint 1 (s = 10)
    // is crossed between t = 0.9 (s = 9) and t = 1.2 (s = 12): 1/3 of the way -> t = 1.0.
    h.at(0.3, {{3.0, -1.25}});
    h.at(0.6, {{6.0, -1.25}});
    h.at(0.9, {{9.0, -1.25}});
    CHECK(h.events.empty());
    CHECK(h.ref.kart(0).checkpoint == 0);
    h.at(1.2, {{12.0, -1.25}});
    REQUIRE(h.count(proto::Event::CHECKPOINT) == 1);
    auto e = h.of(proto::Event::CHECKPOINT)[0];
    CHECK(e.checkpoint() == 1);
    CHECK(e.kart() == 10);
    CHECK(e.tick() == 4);
    CHECK(e.time() == doctest::Approx(1.0));
    CHECK(e.x() == doctest::Approx(10.0));
    CHECK(e.y() == doctest::Approx(-1.25));
    CHECK(h.ref.kart(0).checkpoint == 1);
    CHECK(h.ref.kart(0).passed == 1);
    CHECK(h.ref.kart(0).checkpoint_times[1] == doctest::Approx(1.0));
    CHECK(h.ref.kart(0).progress == doctest::Approx(12.0));

    // One long observation 12 -> 26 over 1.4 s: checkpoint 2 (s = 20) at 8/14 -> t = 1.2 + 0.8 = 2.0.
    h.at(2.6, {{26.0, -1.25}});
    CHECK(h.ref.kart(0).checkpoint == 2);
    CHECK(h.ref.kart(0).passed == 2);
    CHECK(h.ref.kart(0).checkpoint_times[2] == doctest::Approx(2.0));

    // Reverse behind checkpoint 2 (s = 18) and come back (s = 22): it is not passed again.
    h.at(3.0, {{18.0, -1.25}});
    CHECK(h.ref.kart(0).checkpoint == 2);  // never un-passed
    CHECK(h.ref.kart(0).progress == doctest::Approx(18.0));
    h.at(3.4, {{22.0, -1.25}});
    CHECK(h.ref.kart(0).passed == 2);
    CHECK(h.count(proto::Event::CHECKPOINT) == 2);
    CHECK(h.ref.kart(0).checkpoint_times[2] == doctest::Approx(2.0));

    // Then 10 m/s from s = 22 at t = 3.4 in 1 m steps: checkpoint 3 (s = 30) at t = 4.2;
    // the line (s = L) at t = 3.4 + (L - 22) / 10 -> lap 1; 2 L -> finish (laps = 2).
    for (int j = 1; j <= 480; ++j) h.at(3.4 + 0.1 * j, {{22.0 + j, -1.25}});
    const auto& k = h.ref.kart(0);
    // checkpoint_times keeps the last passage: cp 3 at t = 4.2 on lap 1, 4.2 + L / 10 on lap 2.
    CHECK(k.checkpoint_times[3] == doctest::Approx(4.2 + kLen / 10.0));
    auto laps = h.of(proto::Event::LAP);
    REQUIRE(laps.size() == 2);
    CHECK(laps[0].lap() == 1);
    CHECK(laps[0].checkpoint() == 0);
    CHECK(laps[0].time() == doctest::Approx(3.4 + (kLen - 22.0) / 10.0));
    CHECK(laps[1].lap() == 2);
    CHECK(k.finished);
    CHECK(k.lap == 2);
    CHECK(k.passed == 48);  // 2 laps x 24 checkpoints
    CHECK(k.position == 1);
    CHECK(k.finish_time == doctest::Approx(3.4 + (2.0 * kLen - 22.0) / 10.0));
    auto fin = h.of(proto::Event::FINISH);
    REQUIRE(fin.size() == 1);
    CHECK(fin[0].position() == 1);
    CHECK(fin[0].time() == doctest::Approx(k.finish_time));
    // Checkpoint events in order 1, 2, 3, ..., 23, 0, 1, ...
    auto cps = h.of(proto::Event::CHECKPOINT);
    REQUIRE(cps.size() == 48);
    for (size_t i = 0; i < cps.size(); ++i) CHECK(cps[i].checkpoint() == (i + 1) % 24);
    CHECK(cps[2].time() == doctest::Approx(4.2));
    CHECK(cps[23].lap() == 1);  // the line's CHECKPOINT event carries the new lap
    CHECK(h.ref.race_over());
    // After the finish the kart is no longer refereed.
    const size_t before = h.events.size();
    h.at(60.0, {{2.0 * kLen + 12.0, -1.25}});
    CHECK(h.events.size() == before);
    CHECK(h.ref.kart(0).passed == 48);
  }

  SUBCASE("reversing over the start line gains no lap") {
    Harness h(make_config(1, 1), {{0.0, -1.25}});
    h.at(0.2, {{2.0, -1.25}});
    h.at(0.7, {{-3.0, -1.25}});  // 3 m behind the line: s = L - 3
    CHECK(h.ref.kart(0).progress == doctest::Approx(-3.0));
    CHECK(h.ref.kart(0).checkpoint == 0);
    CHECK(h.ref.kart(0).lap == 0);
    h.at(1.2, {{2.0, -1.25}});
    h.at(1.9, {{9.0, -1.25}});
    CHECK(h.events.empty());  // neither the line nor checkpoint 1 passed
    CHECK(h.ref.kart(0).lap == 0);
    CHECK(h.ref.kart(0).passed == 0);
    CHECK(h.ref.kart(0).progress == doctest::Approx(9.0));
    h.at(2.1, {{11.0, -1.25}});  // checkpoint 1 at t = 2.0
    CHECK(h.ref.kart(0).passed == 1);
    CHECK(h.ref.kart(0).checkpoint_times[1] == doctest::Approx(2.0));
  }

  SUBCASE("fill copies the track-relative state") {
    Harness h(make_config(1, 3), {{0.0, -1.25}});
    h.at(1.2, {{12.0, 1.25}});
    proto::KartState ks;
    h.ref.fill(0, ks);
    CHECK(ks.kart() == 10);
    CHECK(ks.s() == doctest::Approx(12.0));
    CHECK(ks.offset() == doctest::Approx(1.25));
    CHECK(ks.checkpoint() == 1);
    CHECK(ks.passed() == 1);
    CHECK(ks.lap() == 0);
    CHECK(ks.on_straight());
    REQUIRE(ks.checkpoint_times_size() == 24);
    CHECK(ks.checkpoint_times(0) == 0.0);
    CHECK(ks.checkpoint_times(1) == doctest::Approx(1.0));  // 0 -> 12 m over 1.2 s
    CHECK(ks.checkpoint_times(2) == -1.0);
    CHECK_FALSE(ks.finished());
    CHECK_FALSE(ks.dnf());
    h.ref.fill(0, ks);  // refilling does not grow the repeated field
    CHECK(ks.checkpoint_times_size() == 24);
  }
}

TEST_CASE("scenario 2: rear-end collision, follower at fault, cooldown") {
  SUBCASE("follower is kart a") {
    // A (kart 10) at s = 20, B (kart 11) at s = 21, same lane: ds = 1.0 > margin 0.5, A behind B.
    Harness h(make_config(2, 3), {{20.0, -1.25}, {21.0, -1.25}});
    const std::vector<std::pair<double, double>> pos = {{20.0, -1.25}, {21.0, -1.25}};
    h.at(1.0, pos, {{0, 1, 0.1}});  // 0.1 < s1 = 0.3 -> A charged
    REQUIRE(h.count(proto::Event::COLLISION) == 1);
    auto e = h.of(proto::Event::COLLISION)[0];
    CHECK(e.kart() == 10);
    CHECK(e.other() == 11);
    CHECK(e.time() == doctest::Approx(1.0));
    CHECK(e.x() == doctest::Approx(20.0));
    CHECK(e.y() == doctest::Approx(-1.25));
    CHECK(h.ref.kart(0).collisions_at_fault == 1);
    CHECK(h.ref.kart(1).collisions_at_fault == 0);
    h.at(1.1, pos, {{0, 1, 0.1}});
    h.at(2.4, pos, {{0, 1, 0.0}});  // 1.4 s after the charge: still cooling down
    CHECK(h.ref.kart(0).collisions_at_fault == 1);
    h.at(2.5, pos, {{0, 1, 0.1}});  // 1.5 s after: charged again
    CHECK(h.ref.kart(0).collisions_at_fault == 2);
    CHECK(h.ref.kart(1).collisions_at_fault == 0);  // the leader is never charged
    h.at(5.0, pos, {{0, 1, 0.4}});                  // 0.4 >= s1: legal
    h.at(7.0, pos, {{0, 1, 0.25}});                 // 0.25 < s1 (though > s0): a follower is charged
    CHECK(h.ref.kart(0).collisions_at_fault == 3);
    CHECK(h.count(proto::Event::COLLISION) == 3);
    CHECK(h.ref.results().karts(0).collisions_at_fault() + h.ref.results().karts(1).collisions_at_fault() == 3);
  }

  SUBCASE("follower is kart b") {
    Harness h(make_config(2, 3), {{21.0, -1.25}, {20.0, -1.25}});
    h.at(1.0, {{21.0, -1.25}, {20.0, -1.25}}, {{0, 1, 0.0}});
    REQUIRE(h.count(proto::Event::COLLISION) == 1);
    CHECK(h.of(proto::Event::COLLISION)[0].kart() == 11);
    CHECK(h.of(proto::Event::COLLISION)[0].other() == 10);
    CHECK(h.ref.kart(0).collisions_at_fault == 0);
    CHECK(h.ref.kart(1).collisions_at_fault == 1);
  }

  SUBCASE("judged by local position across the line") {
    // A at s = L - 0.5, B at s = 0.5: locally B leads by 1.0 although A's race progress is larger.
    Harness h(make_config(2, 3), {{kLen - 0.5, -1.25}, {0.5, -1.25}});
    h.at(1.0, {{kLen - 0.5, -1.25}, {0.5, -1.25}}, {{0, 1, 0.1}});
    CHECK(h.ref.kart(0).collisions_at_fault == 1);
    CHECK(h.ref.kart(1).collisions_at_fault == 0);
  }

  SUBCASE("a touching pair without a gap entry counts as gap 0") {
    Harness h(make_config(2, 3), {{20.0, -1.25}, {21.0, -1.25}});
    h.obs.karts.assign(2, KartDynamics{});
    h.obs.karts[0].position = stadium().point(20.0, -1.25);
    h.obs.karts[1].position = stadium().point(21.0, -1.25);
    h.obs.kart_contacts = {{0, 1}};
    h.ref.observe(1, 1.0, h.obs, h.events);
    CHECK(h.ref.kart(0).collisions_at_fault == 1);
    CHECK(h.ref.kart(1).collisions_at_fault == 0);
  }
}

TEST_CASE("scenario 3: side by side, both responsible for s0") {
  // A at s = 20 lane 1, B at s = 20.3 lane 2: ds = 0.3 within the margin 0.5 -> neither behind.
  const std::vector<std::pair<double, double>> pos = {{20.0, -1.25}, {20.3, 1.25}};
  SUBCASE("gap 0 -> both charged") {
    Harness h(make_config(2, 3), pos);
    h.at(1.0, pos, {{0, 1, 0.0}});
    auto c = h.of(proto::Event::COLLISION);
    REQUIRE(c.size() == 2);
    CHECK(h.ref.kart(0).collisions_at_fault == 1);
    CHECK(h.ref.kart(1).collisions_at_fault == 1);
    CHECK(h.count(proto::Event::COLLISION, 10) == 1);
    CHECK(h.of(proto::Event::COLLISION, 10)[0].other() == 11);
    CHECK(h.of(proto::Event::COLLISION, 11)[0].other() == 10);
    CHECK(h.of(proto::Event::COLLISION, 11)[0].x() == doctest::Approx(20.3));
  }
  SUBCASE("gap 0.2 > s0 -> nobody") {
    Harness h(make_config(2, 3), pos);
    h.at(1.0, pos, {{0, 1, 0.2}});
    CHECK(h.count(proto::Event::COLLISION) == 0);
    h.at(1.1, pos, {{0, 1, 0.04}});  // 0.04 < s0 = 0.05 -> both
    CHECK(h.count(proto::Event::COLLISION) == 2);
  }
  SUBCASE("same gap 0.2 with ds = 0.6 > margin -> the follower is charged") {
    const std::vector<std::pair<double, double>> p2 = {{20.0, -1.25}, {20.6, 1.25}};
    Harness h(make_config(2, 3), p2);
    h.at(1.0, p2, {{0, 1, 0.2}});
    CHECK(h.ref.kart(0).collisions_at_fault == 1);
    CHECK(h.ref.kart(1).collisions_at_fault == 0);
  }
}

namespace {
// Lane of the kart when crossing checkpoint k (k = 0 is the start lane).
// Straight 1 (cps 1-5): changes at cps 1, 2, 3, 4 -> l = 1, 2, 3, 4 (4 > L = 3: one
// illegal change, at cp 4); cp 5 keeps the lane (l stays 4, nothing new).
// Curve (cps 6-11): cp 6 resets (type change); changes at 7, 8, 9, 10, 11 -> l = 5,
// curves are free. Straight 2 (cps 12-17): cp 12 resets; changes at 13, 14, 15 ->
// l = 3 (legal: the curve reset the count), cp 16 -> l = 4: second illegal; cp 17 keeps.
constexpr int kLaneAtCp[24] = {0, 1, 2, 1, 0, 0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 1, 1, 1, 1, 1, 1, 1};

int nearest_checkpoint(double s) {
  const Track& t = stadium();
  int best = 0;
  for (int k = 0; k < t.num_checkpoints(); ++k)
    if (std::abs(t.signed_gap(s, t.checkpoint(k).s)) < std::abs(t.signed_gap(s, t.checkpoint(best).s))) best = k;
  return best;
}

// Drive one kart from s = 0 to `to` at 10 m/s in 1 m steps, lane from kLaneAtCp.
void drive_lanes(Harness& h, double from, double to) {
  for (double s = from + 1.0; s <= to; s += 1.0) h.at(s / 10.0, {{s, kLane[kLaneAtCp[nearest_checkpoint(s)]]}});
}
}  // namespace

TEST_CASE("scenario 4: lane changes on straights and curves") {
  SUBCASE("track limit L = 3") {
    Harness h(make_config(1, 3), {{0.0, kLane[0]}});
    const double cp = stadium().checkpoint(6).s;  // 60
    drive_lanes(h, 0.0, 55.0);                    // past cp 5
    CHECK(h.ref.kart(0).checkpoint == 5);
    CHECK(h.ref.kart(0).lane == 0);
    CHECK(h.ref.kart(0).lane_changes == 4);
    CHECK(h.ref.kart(0).illegal_lane_changes == 1);
    auto ill = h.of(proto::Event::ILLEGAL_LANE_CHANGE);
    REQUIRE(ill.size() == 1);
    CHECK(ill[0].checkpoint() == 4);  // the (L+1)-th change
    CHECK(ill[0].count() == 4);
    CHECK(ill[0].time() == doctest::Approx(4.0));

    drive_lanes(h, 55.0, cp + 1.0);  // cp 6: entering the curve resets the count
    CHECK(h.ref.kart(0).checkpoint == 6);
    CHECK_FALSE(h.ref.kart(0).on_straight);
    CHECK(h.ref.kart(0).lane_changes == 0);

    const double cp12 = stadium().checkpoint(12).s;
    drive_lanes(h, cp + 1.0, cp12 - 2.0);  // through the curve, past cp 11
    CHECK(h.ref.kart(0).checkpoint == 11);
    CHECK(h.ref.kart(0).lane_changes == 5);  // counted, but free on a curve
    CHECK(h.ref.kart(0).illegal_lane_changes == 1);

    drive_lanes(h, cp12 - 2.0, cp12 + 35.0);  // cps 12-15
    CHECK(h.ref.kart(0).checkpoint == 15);
    CHECK(h.ref.kart(0).on_straight);
    CHECK(h.ref.kart(0).lane_changes == 3);
    CHECK(h.ref.kart(0).illegal_lane_changes == 1);

    drive_lanes(h, cp12 + 35.0, cp12 + 55.0);  // cps 16, 17
    CHECK(h.ref.kart(0).checkpoint == 17);
    CHECK(h.ref.kart(0).lane_changes == 4);
    CHECK(h.ref.kart(0).illegal_lane_changes == 2);
    ill = h.of(proto::Event::ILLEGAL_LANE_CHANGE);
    REQUIRE(ill.size() == 2);
    CHECK(ill[1].checkpoint() == 16);
    CHECK(ill[1].count() == 4);
    CHECK(h.ref.results().karts(0).illegal_lane_changes() == 2);
    proto::KartState ks;
    h.ref.fill(0, ks);
    CHECK(ks.lane() == 1);
    CHECK(ks.lane_changes() == 4);
  }

  SUBCASE("rules override the track: L = 4") {
    auto config = make_config(1, 3);
    config.mutable_rules()->set_lane_change_limit(4);
    Harness h(config, {{0.0, kLane[0]}});
    CHECK(h.ref.lane_change_limit() == 4);
    drive_lanes(h, 0.0, stadium().checkpoint(12).s + 55.0);
    CHECK(h.ref.kart(0).checkpoint == 17);
    CHECK(h.ref.kart(0).lane_changes == 4);
    CHECK(h.count(proto::Event::ILLEGAL_LANE_CHANGE) == 0);
  }
}

namespace {
// Drive karts at constant speeds from s = 0 (lap-unaware s, offsets by lane) in 0.1 s steps.
void drive_speeds(Harness& h, const std::vector<double>& v, double until) {
  for (int j = 1; j * 0.1 <= until + 1e-9; ++j) {
    const double t = j * 0.1;
    std::vector<std::pair<double, double>> pos;
    for (size_t i = 0; i < v.size(); ++i) pos.emplace_back(v[i] * t, kLane[i % 4]);
    h.at(t, pos);
  }
}
}  // namespace

TEST_CASE("scenario 5: finishing order and team points") {
  // 4 karts, teams 1, 2, 1, 2, one lap, 12, 11, 10, 9 m/s: finish at L / v in that order.
  SUBCASE("default points 10, 7.5, 6, 4") {
    auto config = make_config(4, 1, {1, 2, 1, 2});
    config.mutable_karts(1)->set_name("Bea");
    config.mutable_karts(0)->set_grid_slot(3);
    Harness h(config, {{0.0, kLane[0]}, {0.0, kLane[1]}, {0.0, kLane[2]}, {0.0, kLane[3]}});
    drive_speeds(h, {12.0, 11.0, 10.0, 9.0}, 28.0);
    REQUIRE(h.ref.race_over());
    auto fin = h.of(proto::Event::FINISH);
    REQUIRE(fin.size() == 4);
    for (int i = 0; i < 4; ++i) {
      CHECK(fin[static_cast<size_t>(i)].kart() == static_cast<uint32_t>(10 + i));
      CHECK(fin[static_cast<size_t>(i)].position() == static_cast<uint32_t>(i + 1));
    }
    const proto::Results r = h.ref.results();
    CHECK(r.race() == "test-race");
    CHECK(r.track() == "stadium");
    CHECK(r.seed() == 7);
    CHECK(r.laps() == 1);
    REQUIRE(r.karts_size() == 4);
    const double points[4] = {10.0, 7.5, 6.0, 4.0};
    const double speed[4] = {12.0, 11.0, 10.0, 9.0};
    for (int i = 0; i < 4; ++i) {
      const auto& k = r.karts(i);
      CHECK(k.kart() == static_cast<uint32_t>(10 + i));
      CHECK(k.position() == static_cast<uint32_t>(i + 1));
      CHECK(k.finished());
      CHECK(k.points() == doctest::Approx(points[i]));
      CHECK(k.finish_time() == doctest::Approx(kLen / speed[i]));
      CHECK(k.laps() == 1);
      CHECK(k.checkpoints() == 24);
      CHECK(k.controller() == "test");
    }
    CHECK(r.karts(0).name() == "kart10");
    CHECK(r.karts(1).name() == "Bea");
    CHECK(r.karts(0).grid_slot() == 3);
    CHECK(r.karts(2).grid_slot() == 2);
    CHECK(r.karts(0).team() == 1);
    CHECK(r.karts(1).team() == 2);
    REQUIRE(r.teams_size() == 2);
    CHECK(r.teams(0).team() == 1);
    CHECK(r.teams(0).points() == doctest::Approx(16.0));  // 10 + 6
    REQUIRE(r.teams(0).karts_size() == 2);
    CHECK(r.teams(0).karts(0) == 10);
    CHECK(r.teams(0).karts(1) == 12);
    CHECK(r.teams(1).team() == 2);
    CHECK(r.teams(1).points() == doctest::Approx(11.5));  // 7.5 + 4
  }

  SUBCASE("custom points table; team 2 wins") {
    auto config = make_config(4, 1, {1, 2, 1, 2});
    config.mutable_rules()->add_points(25.0);
    config.mutable_rules()->add_points(18.0);
    Harness h(config, {{0.0, kLane[0]}, {0.0, kLane[1]}, {0.0, kLane[2]}, {0.0, kLane[3]}});
    drive_speeds(h, {11.0, 12.0, 10.0, 9.0}, 28.0);  // kart 11 first, kart 10 second
    const proto::Results r = h.ref.results();
    REQUIRE(r.karts_size() == 4);
    CHECK(r.karts(0).kart() == 11);
    CHECK(r.karts(0).points() == doctest::Approx(25.0));
    CHECK(r.karts(1).kart() == 10);
    CHECK(r.karts(1).points() == doctest::Approx(18.0));
    CHECK(r.karts(2).points() == 0.0);  // beyond the table
    CHECK(r.karts(3).points() == 0.0);
    REQUIRE(r.teams_size() == 2);
    CHECK(r.teams(0).team() == 2);
    CHECK(r.teams(0).points() == doctest::Approx(25.0));
    CHECK(r.teams(1).points() == doctest::Approx(18.0));
  }

  SUBCASE("two karts finishing in one observation are ordered by crossing time") {
    // Kart 10: L - 1.0 -> L + 0.2 (crosses at 1/1.2 of the step, t = 0.0833);
    // kart 11: L - 0.2 -> L + 1.0 (crosses at 0.2/1.2, t = 0.0167): kart 11 wins.
    Harness h(make_config(2, 1, {1, 2}), {{kLen - 1.0, kLane[1]}, {kLen - 0.2, kLane[2]}});
    h.at(0.1, {{kLen + 0.2, kLane[1]}, {kLen + 1.0, kLane[2]}});
    REQUIRE(h.ref.race_over());
    CHECK(h.ref.kart(1).position == 1);
    CHECK(h.ref.kart(0).position == 2);
    CHECK(h.ref.kart(1).finish_time == doctest::Approx(0.1 * 0.2 / 1.2));
    CHECK(h.ref.kart(0).finish_time == doctest::Approx(0.1 * 1.0 / 1.2));
    auto fin = h.of(proto::Event::FINISH);
    REQUIRE(fin.size() == 2);
    CHECK(fin[0].kart() == 11);
    CHECK(fin[0].position() == 1);
    CHECK(fin[1].kart() == 10);
    CHECK(h.ref.results().teams(0).team() == 2);
  }

  SUBCASE("points_for_position") {
    proto::Rules rules;
    CHECK(points_for_position(rules, 1) == 10.0);
    CHECK(points_for_position(rules, 2) == 7.5);
    CHECK(points_for_position(rules, 3) == 6.0);
    CHECK(points_for_position(rules, 4) == 4.0);
    CHECK(points_for_position(rules, 5) == 0.0);
    CHECK(points_for_position(rules, 0) == 0.0);
    CHECK(points_for_position(rules, -1) == 0.0);
    rules.add_points(3.0);
    CHECK(points_for_position(rules, 1) == 3.0);
    CHECK(points_for_position(rules, 2) == 0.0);
  }
}

TEST_CASE("scenario 6: time limit, DNF") {
  // One lap; kart 10 at 12 m/s finishes at t = L / 12 = 20.47 s. At t = 25 s: kart 11
  // (5 m/s) is at s = 125 (passed cps 1-12: 12), kart 12 (6 m/s) at s = 150 (cps 1-14: 14),
  // kart 13 (5.2 m/s) at s = 130 (12, but ahead of kart 11).
  Harness h(make_config(4, 1, {1, 2, 1, 2}), {{0.0, kLane[0]}, {0.0, kLane[1]}, {0.0, kLane[2]}, {0.0, kLane[3]}});
  drive_speeds(h, {12.0, 5.0, 6.0, 5.2}, 25.0);
  CHECK_FALSE(h.ref.race_over());
  CHECK(h.ref.kart(1).passed == 12);
  CHECK(h.ref.kart(2).passed == 14);
  CHECK(h.ref.kart(3).passed == 12);
  h.ref.close(2500, 25.0, h.events);
  CHECK(h.ref.race_over());
  CHECK(h.count(proto::Event::DNF) == 3);
  CHECK(h.count(proto::Event::DNF, 10) == 0);
  CHECK(h.of(proto::Event::DNF, 11)[0].tick() == 2500);
  CHECK(h.ref.kart(1).dnf);
  CHECK_FALSE(h.ref.kart(0).dnf);
  const proto::Results r = h.ref.results();
  REQUIRE(r.karts_size() == 4);
  CHECK(r.karts(0).kart() == 10);
  CHECK(r.karts(0).position() == 1);
  CHECK(r.karts(0).points() == 10.0);
  CHECK(r.karts(1).kart() == 12);  // most checkpoints
  CHECK(r.karts(2).kart() == 13);  // same checkpoints as 11, more progress
  CHECK(r.karts(3).kart() == 11);
  for (int i = 1; i < 4; ++i) {
    CHECK(r.karts(i).position() == 0);
    CHECK(r.karts(i).points() == 0.0);
    CHECK_FALSE(r.karts(i).finished());
  }
  CHECK(r.teams(0).team() == 1);
  CHECK(r.teams(0).points() == 10.0);
  CHECK(r.teams(1).points() == 0.0);
  // DNF karts are no longer refereed; closing again changes nothing.
  const size_t before = h.events.size();
  h.at(26.0, {{0.0, 0.0}, {kLen, 0.0}, {kLen, 0.0}, {kLen, 0.0}}, {}, {1});
  h.ref.close(2600, 26.0, h.events);
  CHECK(h.events.size() == before);
  CHECK(h.ref.kart(1).passed == 12);
}

TEST_CASE("scenario 7: track limits") {
  SUBCASE("wall contact, one charge per cooldown") {
    Harness h(make_config(1, 3), {{20.0, -1.25}});
    for (int j = 1; j <= 16; ++j) h.at(0.1 * j, {{20.0, -4.8}}, {}, {0});
    // Charged at t = 0.1; next possible at t >= 1.6.
    auto tl = h.of(proto::Event::TRACK_LIMIT);
    REQUIRE(tl.size() == 2);
    CHECK(tl[0].time() == doctest::Approx(0.1));
    CHECK(tl[0].kart() == 10);
    CHECK(tl[1].time() == doctest::Approx(1.6));
    CHECK(h.ref.kart(0).track_limits == 2);
    CHECK(h.ref.results().karts(0).track_limits() == 2);
  }
  SUBCASE("outside the track without a contact; counted once per observation") {
    Harness h(make_config(2, 3), {{20.0, -1.25}, {30.0, 1.25}});
    h.at(1.0, {{20.0, 4.9}, {30.0, 1.25}});  // inside (|offset| <= 5)
    CHECK(h.count(proto::Event::TRACK_LIMIT) == 0);
    h.at(2.0, {{20.0, 5.5}, {30.0, 1.25}});  // outside
    CHECK(h.count(proto::Event::TRACK_LIMIT, 10) == 1);
    h.at(4.0, {{20.0, 5.5}, {30.0, 1.25}}, {}, {0, 0});  // contact and outside: once
    CHECK(h.count(proto::Event::TRACK_LIMIT, 10) == 2);
    CHECK(h.count(proto::Event::TRACK_LIMIT, 11) == 0);
  }
  SUBCASE("cooldown 0: one charge per observation, however many contacts") {
    auto config = make_config(1, 3);
    config.mutable_rules()->set_wall_cooldown(0.0);
    Harness h(config, {{20.0, -1.25}});
    h.at(1.0, {{20.0, 5.5}}, {}, {0, 0});
    h.at(1.1, {{20.0, 5.5}}, {}, {0});
    CHECK(h.count(proto::Event::TRACK_LIMIT) == 2);
  }
}
