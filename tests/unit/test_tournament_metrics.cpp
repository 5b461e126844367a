// Tournament metrics on hand-made results and replays: team wins and ties,
// 1st places, points per race, collisions / lane changes / safety per kart
// per race, target-lane distance with the 1.3 m dead zone and the
// target-speed difference against the plan in force; the report formats.
#include <doctest/doctest.h>

#include <filesystem>

#include "common/replay.h"
#include "common/textproto.h"
#include "tools/tournament/metrics.h"
#include "tools/tournament/report.h"
#include "tools/tournament/shadow.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;
using namespace pitwall::tournament;

namespace {

// Karts 1, 2 of team 1 and 3, 4 of team 2, in finishing order `order` with
// points 10, 7.5, 6, 4 (0 when DNF).
proto::Results results(std::vector<uint32_t> order, std::vector<bool> finished,
                       std::map<uint32_t, std::pair<uint32_t, uint32_t>> faults) {
  const double points[] = {10, 7.5, 6, 4};
  proto::Results r;
  r.set_completed(true);
  std::map<uint32_t, double> team_points{{1, 0}, {2, 0}};
  uint32_t pos = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    auto* k = r.add_karts();
    k->set_kart(order[i]);
    k->set_team(order[i] <= 2 ? 1 : 2);
    k->set_finished(finished[i]);
    k->set_position(finished[i] ? ++pos : 0);
    k->set_points(finished[i] ? points[pos - 1] : 0);
    k->set_collisions_at_fault(faults[order[i]].first);
    k->set_illegal_lane_changes(faults[order[i]].second);
    team_points[k->team()] += k->points();
  }
  for (auto [team, p] : team_points) {
    auto* t = r.add_teams();
    t->set_team(team);
    t->set_points(p);
  }
  return r;
}

const std::map<uint32_t, TeamInfo> kTeams{{1, {"mcts", "mcts-lqng"}}, {2, {"follower", "lane-follower"}}};

proto::RaceRecord record(const proto::Results& r, const std::map<uint32_t, PlanTracking>& tracking,
                         const std::string& track = "oval") {
  proto::RaceRecord rec;
  rec.set_status("finished");
  rec.mutable_race()->set_track(track);
  rec.mutable_race()->set_id("race-" + std::to_string(r.karts(0).kart()) + track);
  for (const auto& m : race_metrics(r, kTeams, tracking)) *rec.add_teams() = m;
  return rec;
}

proto::ReplayRecord plan(uint32_t kart, uint64_t effective,
                         std::vector<std::tuple<uint32_t, uint32_t, double, double, double>> wps) {
  proto::ReplayRecord rec;
  auto* p = rec.mutable_plan();
  p->set_kart(kart);
  p->set_tick(effective - 50);
  p->set_effective_tick(effective);
  for (auto [cp, passed, x, y, v] : wps) {
    auto* w = p->add_waypoints();
    w->set_checkpoint(cp);
    w->set_passed(passed);
    w->set_x(x);
    w->set_y(y);
    w->set_speed(v);
  }
  return rec;
}

// The state of `tick` with kart `kart` (speed v, lap-aware counter passed)
// passing checkpoint cp at (x, y).
proto::ReplayRecord passage(uint64_t tick, uint32_t kart, uint32_t cp, uint32_t passed, double x, double y, double v) {
  proto::ReplayRecord rec;
  auto* st = rec.mutable_state();
  st->set_tick(tick);
  auto* k = st->add_karts();
  k->set_kart(kart);
  k->set_speed(v);
  k->set_passed(passed);
  auto* e = st->add_events();
  e->set_kind(proto::Event::CHECKPOINT);
  e->set_tick(tick);
  e->set_kart(kart);
  e->set_checkpoint(cp);
  e->set_x(x);
  e->set_y(y);
  return rec;
}

}  // namespace

TEST_CASE("wins by team points, ties counted apart, 1st places by the winning kart") {
  // Order 1, 3, 2, 4: team 1 = 10 + 6 = 16, team 2 = 7.5 + 4 = 11.5 -> team 1 wins and has the 1st place.
  auto m = race_metrics(results({1, 3, 2, 4}, {true, true, true, true}, {}), kTeams, {});
  REQUIRE(m.size() == 2);
  CHECK(m[0].team() == "mcts");
  CHECK(m[0].points() == 16.0);
  CHECK(m[1].points() == 11.5);
  CHECK(m[0].win());
  CHECK_FALSE(m[1].win());
  CHECK(m[0].first_place());
  CHECK_FALSE(m[1].first_place());
  // Order 1, 3, 4, 2: team 1 = 10 + 4 = 14, team 2 = 7.5 + 6 = 13.5: the 1st place alone still wins here.
  m = race_metrics(results({1, 3, 4, 2}, {true, true, true, true}, {}), kTeams, {});
  CHECK(m[0].win());
  // Order 3, 1, 2 and 4 DNF: team 1 = 7.5 + 6 = 13.5 beats team 2 = 10 + 0 although team 2 has the 1st place.
  m = race_metrics(results({3, 1, 2, 4}, {true, true, true, false}, {}), kTeams, {});
  CHECK(m[0].points() == 13.5);
  CHECK(m[1].points() == 10.0);
  CHECK(m[0].win());
  CHECK_FALSE(m[1].win());
  CHECK(m[1].first_place());
  // All DNF: 0 = 0, a tie for both, a win for neither.
  m = race_metrics(results({1, 2, 3, 4}, {false, false, false, false}, {}), kTeams, {});
  CHECK(m[0].tie());
  CHECK(m[1].tie());
  CHECK_FALSE(m[0].win());
  CHECK_FALSE(m[1].win());
  CHECK_FALSE(m[0].first_place());
}

TEST_CASE("aggregate: points per race, collisions, lane changes and safety per kart per race") {
  // Race 1: order 1, 3, 2, 4; kart 1: 1 collision + 1 illegal lane change, kart 2: 2 collisions; kart 3: 1 collision.
  const auto r1 = results({1, 3, 2, 4}, {true, true, true, true}, {{1, {1, 1}}, {2, {2, 0}}, {3, {1, 0}}});
  // Race 2: order 3, 4, 1, 2 (team 2 = 17.5, team 1 = 10); kart 2: 1 collision; kart 4: 3 lane changes.
  const auto r2 = results({3, 4, 1, 2}, {true, true, true, true}, {{2, {1, 0}}, {4, {0, 3}}});
  // Race 3: all DNF, a tie.
  const auto r3 = results({1, 2, 3, 4}, {false, false, false, false}, {});
  auto failed = record(r1, {});
  failed.set_status("failed");  // failed races never count
  const auto rows = aggregate({record(r1, {}), record(r2, {}), record(r3, {}), failed});
  REQUIRE(rows.size() == 2);
  // Both teams: 1 win, 1 tie, 1 loss; sorted by wins then points per race.
  const auto& a = rows[0].team() == "mcts" ? rows[0] : rows[1];
  const auto& b = rows[0].team() == "mcts" ? rows[1] : rows[0];
  CHECK(a.races() == 3);
  CHECK(a.wins() == 1);
  CHECK(a.ties() == 1);
  CHECK(a.losses() == 1);
  CHECK(a.first_places() == 1);
  // mcts points: 16 + 10 + 0 = 26 over 3 races = 8.667; follower: 11.5 + 17.5 + 0 = 29 / 3 = 9.667.
  CHECK(a.points_per_race() == doctest::Approx(26.0 / 3));
  CHECK(b.points_per_race() == doctest::Approx(29.0 / 3));
  CHECK(rows[0].team() == "follower");  // equal wins, more points per race
  // mcts: collisions 1 + 2 + 1 = 4 over 2 karts x 3 races = 0.6667; lane changes 1 / 6; safety 5 / 6.
  CHECK(a.collisions() == doctest::Approx(4.0 / 6));
  CHECK(a.lane_changes() == doctest::Approx(1.0 / 6));
  CHECK(a.safety() == doctest::Approx(5.0 / 6));
  // follower: collisions 1 / 6, lane changes 3 / 6, safety 4 / 6.
  CHECK(b.collisions() == doctest::Approx(1.0 / 6));
  CHECK(b.lane_changes() == doctest::Approx(0.5));
  CHECK(b.safety() == doctest::Approx(4.0 / 6));
  CHECK_FALSE(a.planned());
}

TEST_CASE("plan tracking: the plan in force, the 1.3 m dead zone, |v - planned v|, lap-aware waypoints") {
  std::vector<proto::ReplayRecord> recs;
  // Kart 1: plan A in force from tick 100, plan B from tick 200 (recorded out of order on purpose).
  recs.push_back(plan(1, 200, {{5, 5, 50.0, 0.0, 12.0}}));
  recs.push_back(
      plan(1, 100, {{3, 3, 10.0, 0.0, 8.0}, {4, 4, 12.0, 1.0, 8.0}, {5, 5, 30.0, 0.0, 9.0}, {3, 27, 99.0, 99.0, 1.0}}));
  // Tick 50: no plan in force yet -> unmatched.
  recs.push_back(passage(50, 1, 2, 2, 0.0, 0.0, 5.0));
  // Tick 150, checkpoint 3 (passed 3) at (10, 2): d = 2.0 -> max(2.0 - 1.3, 0) = 0.7; |7 - 8| = 1.
  // (Plan A's waypoint for checkpoint 3 of the next lap, passed 27, must not be taken.)
  recs.push_back(passage(150, 1, 3, 3, 10.0, 2.0, 7.0));
  // Tick 180, checkpoint 4 at (12, 0): d = 1.0 inside the dead zone -> 0; |9 - 8| = 1.
  recs.push_back(passage(180, 1, 4, 4, 12.0, 0.0, 9.0));
  // Tick 200, checkpoint 5: plan B is in force from 200: waypoint (50, 0), speed 12; kart at (47, 4): d = 5 -> 3.7; |10
  // - 12| = 2.
  recs.push_back(passage(200, 1, 5, 5, 47.0, 4.0, 10.0));
  // Tick 260: checkpoint 6 is in no waypoint of plan B -> unmatched.
  recs.push_back(passage(260, 1, 6, 6, 0.0, 0.0, 10.0));
  // Kart 3 publishes no plans: not planned, no samples.
  recs.push_back(passage(150, 3, 3, 3, 10.0, 2.0, 7.0));
  const auto t = plan_tracking(recs);
  REQUIRE(t.count(1));
  CHECK(t.at(1).planned);
  CHECK(t.at(1).samples == 3);
  CHECK(t.at(1).unmatched == 2);
  CHECK(t.at(1).lane_distance_sum == doctest::Approx(0.7 + 0.0 + 3.7));
  CHECK(t.at(1).velocity_difference_sum == doctest::Approx(1.0 + 1.0 + 2.0));
  CHECK_FALSE(t.count(3));
  // Lockstep: the plans' period is 50 ticks (tick = effective - 50), so plan A is in force on
  // [100, 150) only; at 150 and 180 its successor (effective 150) was in force but is not in the
  // replay: unmatched, not held against plan A. At 200 plan B (3.7 m, 2 m/s); 260 >= 250 likewise.
  const auto strict = plan_tracking(recs, kLaneDeadZone, true);
  CHECK(strict.at(1).samples == 1);
  CHECK(strict.at(1).unmatched == 4);
  CHECK(strict.at(1).lane_distance_sum == doctest::Approx(3.7));
  CHECK(strict.at(1).velocity_difference_sum == doctest::Approx(2.0));

  // Into a race and a row: mcts (karts 1, 2) is planned; lane dist = 4.4 / 3 = 1.4667, vel diff = 4 / 3.
  const auto r = results({1, 3, 2, 4}, {true, true, true, true}, {});
  const auto rows = aggregate({record(r, t)});
  const auto& a = rows[0].team() == "mcts" ? rows[0] : rows[1];
  const auto& b = rows[0].team() == "mcts" ? rows[1] : rows[0];
  CHECK(a.planned());
  CHECK(a.plan_samples() == 3);
  CHECK(a.lane_distance() == doctest::Approx(4.4 / 3));
  CHECK(a.velocity_difference() == doctest::Approx(4.0 / 3));
  CHECK_FALSE(b.planned());
  CHECK_FALSE(b.has_lane_distance());

  // The same from a replay file.
  const auto path = (test::scratch_dir("pitwall-test-tournament") / "race.replay").string();
  {
    ReplayWriter w(path);
    proto::ReplayRecord h;
    h.mutable_header()->set_format("pitwall-replay-1");
    w.write(h);
    for (const auto& rec : recs) w.write(rec);
    w.finish();
  }
  const auto f = plan_tracking_file(path);
  CHECK(f.at(1).samples == 3);
  CHECK(f.at(1).lane_distance_sum == doctest::Approx(4.4));
}

TEST_CASE("report: markdown table, CSV, JSON round trip, SVG chart - non-planned teams show empty plan columns") {
  std::vector<proto::ReplayRecord> recs;
  recs.push_back(plan(1, 0, {{3, 3, 10.0, 0.0, 8.0}}));
  recs.push_back(passage(10, 1, 3, 3, 10.0, 2.0, 7.0));  // 0.7 m, 1 m/s
  const auto tracking = plan_tracking(recs);
  proto::Schedule schedule;
  schedule.mutable_spec()->set_name("unit");
  schedule.mutable_spec()->add_tracks()->set_name("oval");
  schedule.mutable_spec()->add_tracks()->set_name("complex");
  std::vector<proto::RaceRecord> records;
  for (int i = 0; i < 3; ++i) {
    auto rec =
        record(results({1, 3, 2, 4}, {true, true, true, true}, {{3, {1, 0}}}), tracking, i < 2 ? "oval" : "complex");
    rec.mutable_race()->set_id("r" + std::to_string(i));
    *schedule.add_races() = rec.race();
    records.push_back(rec);
  }
  schedule.add_races()->set_id("never-ran");
  proto::RaceRecord failed;
  failed.set_status("failed");
  failed.mutable_race()->set_id("r-failed");
  failed.mutable_race()->set_track("oval");
  *schedule.add_races() = failed.race();
  records.push_back(failed);
  const auto report = build_report(schedule, records);
  CHECK(report.scheduled() == 5);
  CHECK(report.finished() == 3);
  CHECK(report.failed() == 1);
  CHECK(report.missing() == 1);
  REQUIRE(report.tracks_size() == 2);
  CHECK(report.tracks(0).races() == 2);
  CHECK(report.tracks(1).races() == 1);
  REQUIRE(report.overall_size() == 2);
  CHECK(report.overall(0).team() == "mcts");  // 3 wins
  CHECK(report.overall(0).wins() == 3);

  const std::string md = markdown_table(report.overall());
  CHECK(md.find("| controller | races | wins | ties | 1st places | points/race | collisions | lane changes | safety | "
                "lane dist (m) | vel diff (m/s) |") == 0);
  // mcts: 16 points per race, no faults, lane dist 0.7, vel diff 1.
  CHECK(md.find("| mcts (mcts-lqng) | 3 | 3 | 0 | 3 | 16.00 | 0.000 | 0.000 | 0.000 | 0.700 | 1.000 |") !=
        std::string::npos);
  // follower: 11.5 per race, 1 collision per race over 2 karts = 0.5 per kart per race; plan columns empty.
  CHECK(md.find("| follower (lane-follower) | 3 | 0 | 0 | 0 | 11.50 | 0.500 | 0.000 | 0.500 |  |  |") !=
        std::string::npos);
  const std::string full = report_markdown(report);
  CHECK(full.find("5 scheduled, 3 finished, 1 failed, 1 missing; 0 finished but not clean (not counted), 0 retried.") !=
        std::string::npos);
  CHECK(full.find("Flagged races") == std::string::npos);
  CHECK(full.find("r-failed") != std::string::npos);
  CHECK(full.find("chart-oval.svg") != std::string::npos);

  const std::string csv = report_csv(report);
  CHECK(csv.find("track,team,controller,races,wins,") == 0);
  CHECK(csv.find("all,mcts,mcts-lqng,3,3,0,0,3,16.0000,0.0000,0.0000,0.0000,0.7000,1.0000,3,plans\n") !=
        std::string::npos);
  CHECK(csv.find("oval,follower,lane-follower,2,0,0,2,0,11.5000,0.5000,0.0000,0.5000,,,0,\n") != std::string::npos);

  const auto back = parse_report_json(report_json(report));
  CHECK(back.SerializeAsString() == report.SerializeAsString());

  const std::string svg = track_chart_svg(report.tracks(0));
  CHECK(svg.rfind("<svg", 0) == 0);
  CHECK(svg.find("oval: 2 races") != std::string::npos);
  CHECK(svg.find("team points per race") != std::string::npos);
  CHECK(svg.find("<title>mcts: 16.00</title>") != std::string::npos);
  CHECK(svg.find("</svg>") != std::string::npos);
}

TEST_CASE("report: a race with late controls or a lost agent is flagged and not counted, a retried one is listed") {
  proto::Schedule schedule;
  schedule.mutable_spec()->set_name("unit");
  schedule.mutable_spec()->add_tracks()->set_name("oval");
  std::vector<proto::RaceRecord> records;
  for (int i = 0; i < 4; ++i) {
    const auto res = results({1, 3, 2, 4}, {true, true, true, true}, {});
    auto rec = record(res, {});
    *rec.mutable_results() = res;
    rec.mutable_race()->set_id("r" + std::to_string(i));
    rec.set_attempts(1);
    if (i == 1) rec.mutable_results()->mutable_karts(0)->set_late_controls(2);  // the guard ran out twice
    if (i == 2) rec.mutable_results()->mutable_karts(3)->set_agent_lost(1);
    if (i == 3) rec.set_attempts(2);  // finished cleanly on its second attempt
    *schedule.add_races() = rec.race();
    records.push_back(rec);
  }
  CHECK(clean_result(records[0]));
  CHECK_FALSE(clean_result(records[1]));
  CHECK_FALSE(clean_result(records[2]));
  CHECK(clean_result(records[3]));
  CHECK(flag_of(records[0]).empty());
  CHECK(flag_of(records[1]) == "late controls 2");
  CHECK(flag_of(records[2]) == "agents lost 1");
  CHECK(flag_of(records[3]) == "2 attempts");
  const auto report = build_report(schedule, records);
  CHECK(report.finished() == 4);
  CHECK(report.unclean() == 2);
  CHECK(report.retried() == 1);
  REQUIRE(report.flagged_races_size() == 3);
  CHECK(report.flagged_races(0) == "r1: late controls 2");
  CHECK(report.tracks(0).races() == 2);  // r0 and r3
  REQUIRE(report.overall_size() == 2);
  CHECK(report.overall(0).races() == 2);
  const std::string md = report_markdown(report);
  CHECK(md.find("4 finished, 0 failed, 0 missing; 2 finished but not clean (not counted), 1 retried.") !=
        std::string::npos);
  CHECK(md.find("- r2: agents lost 1") != std::string::npos);
  CHECK(md.find("- r3: 2 attempts") != std::string::npos);
}

TEST_CASE("head to head: per pairing per track, races won by each side by team points, ties apart") {
  // Three teams; ids 1 and 2 in each race (team 1 = the schedule's team_a).
  auto race = [](const std::string& a, const std::string& b, std::vector<uint32_t> order, const std::string& track,
                 int i) {
    const std::map<uint32_t, TeamInfo> teams{{1, {a, a}}, {2, {b, b}}};
    const auto res = results(order, {true, true, true, true}, {});
    proto::RaceRecord rec;
    rec.set_status("finished");
    rec.mutable_race()->set_track(track);
    rec.mutable_race()->set_id(a + "-" + b + "-" + track + std::to_string(i));
    for (const auto& m : race_metrics(res, teams, {})) *rec.add_teams() = m;
    return rec;
  };
  const std::vector<uint32_t> a_wins{1, 3, 2, 4}, b_wins{3, 1, 4, 2}, tie{1, 3, 4, 2};  // 16-11.5, 11.5-16, 14-13.5
  const std::vector<uint32_t> dnf_tie{1, 2, 3, 4};
  proto::Schedule schedule;
  schedule.mutable_spec()->set_name("unit");
  schedule.mutable_spec()->add_tracks()->set_name("oval");
  schedule.mutable_spec()->add_tracks()->set_name("complex");
  std::vector<proto::RaceRecord> records;
  // mcts vs fixed on the oval: 3 wins to 1; on the complex track 0 to 2 and one tie (all DNF).
  records.push_back(race("mcts", "fixed", a_wins, "oval", 0));
  records.push_back(race("mcts", "fixed", a_wins, "oval", 1));
  records.push_back(race("mcts", "fixed", tie, "oval", 2));  // 14 to 13.5: a win for mcts
  records.push_back(race("mcts", "fixed", b_wins, "oval", 3));
  records.push_back(race("mcts", "fixed", b_wins, "complex", 0));
  records.push_back(race("mcts", "fixed", b_wins, "complex", 1));
  auto all_dnf = race("mcts", "fixed", dnf_tie, "complex", 2);
  for (auto& m : *all_dnf.mutable_teams()) m.set_points(0);
  records.push_back(all_dnf);
  // fixed vs e2e on the oval, e2e seated as team 1 once: counted in the same pairing.
  records.push_back(race("fixed", "e2e", a_wins, "oval", 0));
  records.push_back(race("e2e", "fixed", a_wins, "oval", 1));
  auto flagged = race("fixed", "e2e", a_wins, "oval", 2);  // not clean: not counted
  flagged.mutable_results()->add_karts()->set_agent_lost(1);
  records.push_back(flagged);
  for (const auto& r : records) *schedule.add_races() = r.race();

  const auto report = build_report(schedule, records);
  REQUIRE(report.tracks_size() == 2);
  const auto& oval = report.tracks(0).head_to_head();
  REQUIRE(oval.size() == 2);
  CHECK(oval[0].team_a() == "mcts");
  CHECK(oval[0].team_b() == "fixed");
  CHECK(oval[0].races() == 4);
  CHECK(oval[0].wins_a() == 3);
  CHECK(oval[0].wins_b() == 1);
  CHECK(oval[0].ties() == 0);
  CHECK(oval[1].team_a() == "fixed");
  CHECK(oval[1].team_b() == "e2e");
  CHECK(oval[1].races() == 2);
  CHECK(oval[1].wins_a() == 1);
  CHECK(oval[1].wins_b() == 1);
  const auto& complex = report.tracks(1).head_to_head();
  REQUIRE(complex.size() == 1);
  CHECK(complex[0].races() == 3);
  CHECK(complex[0].wins_a() == 0);
  CHECK(complex[0].wins_b() == 2);
  CHECK(complex[0].ties() == 1);
  // Over all tracks: mcts vs fixed 3-3-1; each side's wins agree with the table's wins.
  REQUIRE(report.head_to_head_size() == 2);
  CHECK(report.head_to_head(0).wins_a() == 3);
  CHECK(report.head_to_head(0).wins_b() == 3);
  CHECK(report.head_to_head(0).ties() == 1);
  for (const auto& row : report.tracks(0).rows()) {
    uint32_t wins = 0;
    for (const auto& h : oval)
      wins += h.team_a() == row.team() ? h.wins_a() : h.team_b() == row.team() ? h.wins_b() : 0;
    CHECK(wins == row.wins());
  }

  const std::string md = report_markdown(report);
  CHECK(md.find("Head to head on oval:\n\n| row vs column (wins-losses-ties) |") != std::string::npos);
  // Rows in the table's order (mcts 3 wins, fixed 2, e2e 1); the diagonal and pairs that never met are empty.
  CHECK(md.find("| mcts |  | 3-1-0 |  |\n| fixed | 1-3-0 |  | 1-1-0 |\n| e2e |  | 1-1-0 |  |\n") != std::string::npos);
  CHECK(md.find("| fixed |  | 2-0-1 |\n| mcts | 0-2-1 |  |\n") != std::string::npos);  // fixed leads there
  const auto back = parse_report_json(report_json(report));
  CHECK(back.SerializeAsString() == report.SerializeAsString());
  CHECK(report_json(report).find("\"head_to_head\"") != std::string::npos);
}

TEST_CASE("shadow planner's states: checkpoint times restored from the CHECKPOINT events before them") {
  CheckpointTimes times(4);
  proto::WorldState st;
  st.set_tick(1);
  auto* k = st.add_karts();
  k->set_kart(7);
  k->set_checkpoint(2);  // starts at checkpoint 2
  times.restore(st);
  REQUIRE(st.karts(0).checkpoint_times_size() == 4);
  CHECK(st.karts(0).checkpoint_times(2) == 0.0);
  CHECK(st.karts(0).checkpoint_times(3) == -1.0);
  // Tick 2: passes checkpoint 3 at 0.42 s; tick 3: no event, the time stays.
  st.mutable_karts(0)->set_checkpoint(3);
  st.mutable_karts(0)->set_passed(1);
  auto* e = st.add_events();
  e->set_kind(proto::Event::CHECKPOINT);
  e->set_kart(7);
  e->set_checkpoint(3);
  e->set_time(0.42);
  st.set_tick(2);
  times.restore(st);
  CHECK(st.karts(0).checkpoint_times(3) == 0.42);
  st.clear_events();
  st.mutable_karts(0)->clear_checkpoint_times();
  st.set_tick(3);
  times.restore(st);
  CHECK(st.karts(0).checkpoint_times(3) == 0.42);
  CHECK(st.karts(0).checkpoint_times(2) == 0.0);
  CHECK(st.karts(0).checkpoint_times(0) == -1.0);
}
