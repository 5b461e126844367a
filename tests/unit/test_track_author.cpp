// Writing tracks (common/track_author.h, the loader's checks): solved
// straights, the centre-point polygon, gentle bends that count as straight
// for the lane-change rule, and the clearance between parts of the track.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "common/rules.h"
#include "common/track.h"
#include "common/track_author.h"
#include "tests/unit/track_text.h"

using pitwall::SectionType;
using pitwall::Track;
using pitwall::TrackError;

namespace {

using pitwall::test::contains;
using pitwall::test::notch_track;
using pitwall::test::parse_track;
using pitwall::test::track_error;

constexpr double kPi = std::numbers::pi;

// The centre line's end meets its start: the point just before s = length
// is the start point, the heading there the start heading.
void check_closes(const Track& t, double tol = 1e-6) {
  const Eigen::Vector2d start = t.centre(0.0), end = t.centre(t.length() - 1e-9);
  CHECK((end - start).norm() < tol);
  CHECK(std::abs(std::remainder(t.heading(t.length() - 1e-9) - t.heading(0.0), 2 * kPi)) < tol);
}

// The issue's circuit, left loop: a 142 m straight into a 180-degree hairpin,
// a fast S (35 degrees each way), a 70-degree right corner, a 120-degree
// sweeper, right-left-right esses (35, 70, 35), a 110-degree corner and a back
// straight kinked by 20 degrees. The corners sum to 180 - 70 + 120 + 110 + 20
// = 360; two straights (headings 110 and 340 degrees) are solved.
const std::string kHand = R"(name: "hand"
segments { straight { length: 142 } }
segments { arc { radius: 10 angle_deg: 180 } }
segments { straight { length: 25 } }
segments { arc { radius: 40 angle_deg: -35 } }
segments { arc { radius: 40 angle_deg: 35 } }
segments { straight { length: 10 } }
segments { arc { radius: 20 angle_deg: -70 } }
segments { straight { solve: true } }
segments { arc { radius: 25 angle_deg: 120 } }
segments { straight { length: 12 } }
segments { arc { radius: 15 angle_deg: -35 } }
segments { arc { radius: 15 angle_deg: 70 } }
segments { arc { radius: 15 angle_deg: -35 } }
segments { straight { length: 15 } }
segments { arc { radius: 12 angle_deg: 110 } }
segments { straight { solve: true } }
segments { arc { radius: 40 angle_deg: 20 } }
segments { straight { length: 5 } }
)";

// A CCW oval 60 x 20 with corners of radius 20, one straight written as TEXT.
std::string oval_with(const std::string& text) {
  return "name: \"o\"\nsegments { straight { length: 60 } }\nsegments { arc { radius: 20 angle_deg: 90 } }\n"
         "segments { straight { length: 20 } }\nsegments { arc { radius: 20 angle_deg: 90 } }\nsegments { straight " +
         text +
         " }\nsegments { arc { radius: 20 angle_deg: 90 } }\nsegments { straight { length: 20 } }\n"
         "segments { arc { radius: 20 angle_deg: 90 } }\n";
}

}  // namespace

TEST_CASE("solve: one straight of a symmetric layout takes the missing length") {
  const Track t = Track::from_proto(parse_track(oval_with("{ solve: true }")));
  CHECK(t.spec().segments(4).straight().length() == doctest::Approx(60.0).epsilon(1e-12));
  CHECK_FALSE(t.spec().segments(4).straight().has_solve());
  CHECK(t.length() == doctest::Approx(160.0 + 40.0 * kPi));
  CHECK(t.num_checkpoints() == 24);  // as the file with length: 60
  check_closes(t);
}

TEST_CASE("solve: the issue's circuit closes with two straights of irrational length") {
  const Track t = Track::from_proto(parse_track(kHand));
  const double a = t.spec().segments(7).straight().length(), b = t.spec().segments(15).straight().length();
  CHECK(a > 10.0);
  CHECK(b > 10.0);
  CHECK(std::abs(a - std::round(a)) > 1e-3);  // not a length one would write by hand
  check_closes(t);
  CHECK(t.length() == doctest::Approx(488.811).epsilon(1e-5));
  CHECK(a == doctest::Approx(23.47).epsilon(1e-3));
  CHECK(b == doctest::Approx(25.60).epsilon(1e-3));
  // The closed spec loads to the same track: no solve left, same checkpoints.
  const Track again = Track::from_proto(t.spec());
  CHECK(again.length() == t.length());
  REQUIRE(again.num_checkpoints() == t.num_checkpoints());
  for (int k = 0; k < t.num_checkpoints(); ++k) CHECK(again.checkpoint(k).s == t.checkpoint(k).s);
  // Checkpoints are even on every piece: the 142 m straight has 14 of 142 / 14 m.
  for (int k = 0; k < 14; ++k) CHECK(t.checkpoint(k).length == doctest::Approx(142.0 / 14.0));
  CHECK(t.checkpoint(14).type == SectionType::Curve);  // the hairpin
}

TEST_CASE("solve: refusals say what to change") {
  // A heading that cannot close: 90 + 90 + 90 + 80 = 350 degrees.
  std::string bad = oval_with("{ solve: true }");
  bad.replace(bad.rfind("angle_deg: 90"), 13, "angle_deg: 80");
  CHECK(contains(track_error(bad), "the corners turn 350 deg in all, a closed track turns +360 or -360 (10 deg off)"));
  // One solved straight cannot take up a gap across it: the 20 m side made 25.
  std::string across = oval_with("{ solve: true }");
  across.replace(across.find("length: 20"), 10, "length: 25");
  CHECK(
      contains(track_error(across), "segments[4].straight.solve: one straight cannot close this loop: the gap is 5 m"));
  CHECK(contains(track_error(across), "mark a second straight"));
  // Two parallel solved straights.
  std::string parallel = oval_with("{ solve: true }");
  parallel.replace(parallel.find("length: 60"), 10, "solve: true");
  CHECK(contains(track_error(parallel), "segments[0] and segments[4]: the two solved straights are (nearly) parallel"));
  // The loop would need a negative length: the issue's circuit with 35 m more after the kink.
  std::string negative = kHand;
  negative.replace(negative.rfind("length: 5 }"), 11, "length: 40 }");
  CHECK(
      contains(track_error(negative), "segments[15].straight.solve: the loop closes only with a length of -17.3302 m"));
  // Length and solve together; three solved straights.
  CHECK(contains(track_error(oval_with("{ length: 60 solve: true }")), "give a length or solve: true, not both"));
  std::string three = oval_with("{ solve: true }");
  three.replace(three.find("length: 60"), 10, "solve: true");
  three.replace(three.find("length: 20"), 10, "solve: true");
  CHECK(contains(track_error(three), "at most two straights may be solved (3 are)"));
}

TEST_CASE("centre points: a rounded rectangle") {
  // 100 x 60 rectangle, corners of radius 15: four straights of 70 and 30 m,
  // four quarter circles. Starts at the exit of the corner at (0, 0).
  const Track t = Track::from_proto(parse_track(R"(name: "box" corner_radius: 15
centre_points { x: 0 y: 0 } centre_points { x: 100 y: 0 } centre_points { x: 100 y: 60 radius: 10 }
centre_points { x: 0 y: 60 })"));
  CHECK(t.spec().centre_points_size() == 0);
  CHECK(t.spec().start_x() == doctest::Approx(15.0));
  CHECK(t.spec().start_y() == doctest::Approx(0.0));
  CHECK(t.spec().start_heading_deg() == doctest::Approx(0.0));
  // 2 (100 + 60) - 6 * 15 - 2 * 10 + 3 (15 pi / 2) + 10 pi / 2.
  CHECK(t.length() == doctest::Approx(320.0 - 110.0 + 22.5 * kPi + 5.0 * kPi));
  REQUIRE(t.spec().segments_size() == 8);
  CHECK(t.spec().segments(0).straight().length() == doctest::Approx(100.0 - 15.0 - 15.0));
  CHECK(t.spec().segments(1).arc().angle_deg() == doctest::Approx(90.0));
  CHECK(t.spec().segments(3).arc().radius() == 10.0);
  check_closes(t);
}

TEST_CASE("centre points: refusals name the points") {
  CHECK(contains(track_error("name: \"x\" centre_points { x: 0 y: 0 } centre_points { x: 10 y: 0 }"),
                 "centre_points: at least 3 points are needed, 2 given"));
  // Radius 40 corners need 40 m of each edge end: the 60 m edge is too short.
  CHECK(contains(track_error(R"(name: "x" corner_radius: 40
centre_points { x: 0 y: 0 } centre_points { x: 200 y: 0 } centre_points { x: 200 y: 60 } centre_points { x: 0 y: 60 })"),
                 "centre_points[1] to [2]: their corners need 80 m of the 60 m between the points"));
  // A figure of eight turns 0 degrees in all.
  CHECK(contains(track_error(R"(name: "x" corner_radius: 8
centre_points { x: 0 y: 0 } centre_points { x: 100 y: 100 } centre_points { x: 100 y: 0 } centre_points { x: 0 y: 100 })"),
                 "the corners turn 0 deg in all"));
  CHECK(contains(track_error("name: \"x\" start_x: 3 centre_points { x: 0 y: 0 } centre_points { x: 100 y: 0 } "
                             "centre_points { x: 50 y: 80 }"),
                 "leave out start_x"));
  CHECK(contains(track_error("name: \"x\" corner_radius: 4 centre_points { x: 0 y: 0 } centre_points { x: 100 y: 0 } "
                             "centre_points { x: 50 y: 80 }"),
                 "centre_points[0].radius: 4 must exceed half the track width (5)"));
}

TEST_CASE("lane rule: a 20-degree kink does not split a straight, a 40-degree bend does") {
  // Left loop: 50 m, kink +20 (r 40), 50 m, then the rest of a rounded
  // rectangle; the corners sum to 20 + 70 + 90 + 90 + 90 = 360.
  const std::string text = R"(name: "kink"
segments { straight { length: 50 } }
segments { arc { radius: 40 angle_deg: KINK LANE } }
segments { straight { length: 50 } }
segments { arc { radius: 20 angle_deg: REST } }
segments { straight { solve: true } }
segments { arc { radius: 20 angle_deg: 90 } }
segments { straight { solve: true } }
segments { arc { radius: 20 angle_deg: 90 } }
segments { straight { length: 60 } }
segments { arc { radius: 20 angle_deg: 90 } }
)";
  auto track = [&](double kink, const std::string& lane = "") {
    std::string s = text;
    s.replace(s.find("KINK"), 4, std::to_string(kink));
    s.replace(s.find("LANE"), 4, lane);
    s.replace(s.find("REST"), 4, std::to_string(90.0 - kink));
    return Track::from_proto(parse_track(s));
  };
  const Track t = track(20.0);
  // Checkpoints 0-4 on the first straight, 5 on the kink, 6-10 on the next.
  REQUIRE(t.checkpoint(5).s == doctest::Approx(50.0));
  CHECK(t.checkpoint(5).type == SectionType::Straight);
  CHECK(t.checkpoint(5).radius == 40.0);  // the geometry stays the arc's
  CHECK(t.checkpoint(5).angle == doctest::Approx(20.0 * kPi / 180.0));
  // A kart changing lane at every checkpoint of the 105 m: the counter never
  // resets, so the limit L = 3 is passed at the fourth change.
  int l = 0, illegal = 0;
  for (int k = 1; k <= 10; ++k) {
    const int l_prev = l;
    l = pitwall::next_lane_changes(l, t.is_straight(k - 1), t.is_straight(k), k % 2, (k + 1) % 2);
    illegal += pitwall::illegal_lane_change(l_prev, l, t.is_straight(k), t.lane_change_limit()) ? 1 : 0;
  }
  CHECK(l == 10);
  CHECK(illegal == 7);
  // 40 degrees is a curve of its own; a piece's lane_rule overrides the threshold.
  CHECK(track(40.0).checkpoint(5).type == SectionType::Curve);
  CHECK(track(20.0, "lane_rule: LANE_RULE_CURVE").checkpoint(5).type == SectionType::Curve);
  CHECK(track(40.0, "lane_rule: LANE_RULE_STRAIGHT").checkpoint(5).type == SectionType::Straight);
  // The threshold is the track's straight_bend_deg.
  pitwall::proto::Track spec = track(20.0).spec();
  spec.set_straight_bend_deg(15.0);
  CHECK(Track::from_proto(spec).checkpoint(5).type == SectionType::Curve);
}

TEST_CASE("lane rule: a bend is the run of arcs turning one way") {
  // Two +15 degree arcs back to back make a 30-degree bend: a curve.
  const pitwall::proto::Track spec = parse_track(R"(name: "b"
segments { straight { length: 50 } } segments { arc { radius: 40 angle_deg: 15 } }
segments { arc { radius: 40 angle_deg: 15 } } segments { arc { radius: 40 angle_deg: -15 } })");
  const std::vector<bool> s = pitwall::straight_for_lanes(spec);
  CHECK(s == std::vector<bool>{true, false, false, true});
}

namespace {

// A stadium whose 180-degree ends are drawn as 9 points each on a circle of
// radius 40 m: corners of 22.5 degrees (11.25 where they meet the 150 m
// sides), each gentler than straight_bend_deg alone.
std::string stadium_of_points(const std::string& extra) {
  std::string text = "name: \"p\"\ncorner_radius: 15\n" + extra;
  auto end = [&](double cx, double from_deg) {
    for (int k = 0; k <= 8; ++k) {
      const double a = (from_deg + 22.5 * k) * kPi / 180.0;
      text += "centre_points { x: " + std::to_string(cx + 40.0 * std::cos(a)) +
              " y: " + std::to_string(40.0 + 40.0 * std::sin(a)) + " }\n";
    }
  };
  end(150.0, -90.0);
  end(0.0, 90.0);
  return text;
}

}  // namespace

TEST_CASE("lane rule: gentle corners that turn together within bend_window are a curve") {
  const Track t = Track::from_proto(parse_track(stadium_of_points("")));
  const std::vector<bool> s = pitwall::straight_for_lanes(t.spec());
  int arcs = 0, long_straights = 0;
  for (int i = 0; i < t.spec().segments_size(); ++i) {
    const auto& seg = t.spec().segments(i);
    if (seg.has_arc()) {
      ++arcs;
      CHECK(std::abs(seg.arc().angle_deg()) < 30.0);
      CHECK_FALSE(s[static_cast<size_t>(i)]);  // every corner of the ends
    } else if (seg.straight().length() > 100.0) {
      ++long_straights;
      CHECK(s[static_cast<size_t>(i)]);  // the sides
    } else {
      CHECK_FALSE(s[static_cast<size_t>(i)]);  // the short edges between the ends' corners
    }
  }
  CHECK(arcs == 18);
  CHECK(long_straights == 2);
  // bend_window 0: each corner counts alone, and the whole loop is straight.
  const std::vector<bool> alone =
      pitwall::straight_for_lanes(Track::from_proto(parse_track(stadium_of_points("bend_window: 0\n"))).spec());
  CHECK(alone == std::vector<bool>(alone.size(), true));
}

TEST_CASE("lane rule: what the window holds, and what it leaves to the run rule") {
  // Two +20 degree arcs of radius 20 (6.98 m each) with a straight of `gap`
  // between: a 30 m window holds both whole when gap <= 30 - 2 * 6.98 = 16.04,
  // 40 degrees; at gap 20 it holds 10 m of arc at most, 20 * 10 / 6.98 = 28.6.
  auto pair = [](double gap) {
    return pitwall::straight_for_lanes(
        parse_track("name: \"k\"\nsegments { straight { length: 100 } } segments { arc { radius: 20 angle_deg: 20 } }\n"
                    "segments { straight { length: " +
                    std::to_string(gap) +
                    " } } segments { arc { radius: 20 angle_deg: 20 } }\nsegments { straight { length: 100 } }"));
  };
  CHECK(pair(16.0) == std::vector<bool>{true, false, false, false, true});
  CHECK(pair(20.0) == std::vector<bool>{true, true, true, true, true});
  // Kinks that alternate (+20, -20, +20, 5 m apart) turn at most 20 degrees net.
  const std::vector<bool> zigzag = pitwall::straight_for_lanes(parse_track(R"(name: "z"
segments { straight { length: 100 } } segments { arc { radius: 20 angle_deg: 20 } }
segments { straight { length: 5 } } segments { arc { radius: 20 angle_deg: -20 } }
segments { straight { length: 5 } } segments { arc { radius: 20 angle_deg: 20 } }
segments { straight { length: 100 } })"));
  CHECK(zigzag == std::vector<bool>(7, true));
  // Beside a corner of its own the run rule decides alone: esses of +29.4,
  // -55.1 and +25.7 degrees (gen-9739's) keep their gentle arcs straight,
  // though the two turn 55 degrees the same way within 29 m.
  const std::vector<bool> esses = pitwall::straight_for_lanes(parse_track(R"(name: "e"
segments { straight { length: 100 } } segments { arc { radius: 14.9 angle_deg: 29.4 } }
segments { arc { radius: 14.9 angle_deg: -55.1 } } segments { arc { radius: 14.9 angle_deg: 25.7 } }
segments { straight { length: 100 } })"));
  CHECK(esses == std::vector<bool>{true, true, false, true, true});
  // A +20 degree kink 10 m after a +90 degree corner of the same way stays
  // straight (a window holding the kink and 13 m of the corner would turn
  // 70 degrees, were the corner counted).
  const std::vector<bool> kink = pitwall::straight_for_lanes(parse_track(R"(name: "c"
segments { straight { length: 100 } } segments { arc { radius: 15 angle_deg: 90 } }
segments { straight { length: 10 } } segments { arc { radius: 20 angle_deg: 20 } }
segments { straight { length: 100 } })"));
  CHECK(kink == std::vector<bool>{true, false, true, true, true});
}

TEST_CASE("clearance: a layout too tight is refused with the two places named") {
  // The notch's hairpin centre line comes down to y = 40 - depth above the
  // first straight (y = 0).
  // Depth 29: the bottom's centre line at y = 11, 1 m between the walls (they do not touch).
  const std::string err = track_error(notch_track("29"));
  CHECK(contains(err, "segments: two parts of the track are too close: near s = "));
  CHECK(contains(err, "(segments[0]) and s = "));
  CHECK(contains(err, "(segments[7]) the centre lines are 11 m apart, 1 m between the walls; min_clearance is 2 m"));
  // The hairpin's bottom is above s = 50 of the first straight (x = 60).
  const double s_a = std::stod(err.substr(err.find("near s = ") + 9));
  CHECK(s_a == doctest::Approx(50.0).epsilon(0.02));
  // With min_clearance 0.5 it loads; at depth 26 (4 m between the walls) it loads as is.
  CHECK(track_error("min_clearance: 0.5\n" + notch_track("29")) == "");
  CHECK(track_error(notch_track("26")) == "");
  // The hairpin's own legs, 20 m apart centre to centre, are not a clearance problem.
  CHECK(track_error(notch_track("15")) == "");
}

TEST_CASE("clearance: a hairpin whose legs run close together") {
  // A long thin loop: two 100 m straights joined by 180-degree hairpins of
  // radius R, legs 2R apart. R = 6: 2 m between the walls (the limit); R = 5.5:
  // 1 m, refused.
  auto loop = [](double r) {
    return "name: \"thin\"\nsegments { straight { length: 100 } }\nsegments { arc { radius: " + std::to_string(r) +
           " angle_deg: 180 } }\nsegments { straight { length: 100 } }\nsegments { arc { radius: " + std::to_string(r) +
           " angle_deg: 180 } }\n";
  };
  CHECK(track_error(loop(6.2)) == "");
  CHECK(contains(track_error(loop(5.5)), "the centre lines are 11 m apart, 1 m between the walls"));
}

TEST_CASE("examples: the files of docs/tracks.md load as described") {
  const std::string dir = std::string(PITWALL_SOURCE_DIR) + "/tracks/examples/";
  const Track hand = Track::load(dir + "hairpin-490.track");
  CHECK(hand.length() == doctest::Approx(488.811).epsilon(1e-5));
  CHECK(hand.spec().segments(7).straight().length() == doctest::Approx(23.47).epsilon(1e-3));
  CHECK(hand.spec().segments(15).straight().length() == doctest::Approx(25.60).epsilon(1e-3));
  check_closes(hand);
  const Track points = Track::load(dir + "stadium-points.track");
  check_closes(points);
  REQUIRE(points.spec().segments(7).has_arc());
  CHECK(points.spec().segments(7).arc().angle_deg() == doctest::Approx(-20.8).epsilon(1e-2));
  CHECK(pitwall::straight_for_lanes(points.spec())[7]);
  // Traced from 30 points: the ends are curves, the sides straights
  // (a straight section, a curve, a straight, a curve across the start).
  const Track traced = Track::load(dir + "traced-ellipse.track");
  check_closes(traced);
  int changes = 0, curves = 0;
  for (int i = 0; i < traced.num_checkpoints(); ++i) {
    changes += traced.checkpoint(i).type != traced.checkpoint(i + 1).type ? 1 : 0;
    curves += traced.checkpoint(i).type == SectionType::Curve ? 1 : 0;
  }
  CHECK(changes == 4);
  CHECK(curves == 24);
}

TEST_CASE("centre points: a point's lane_rule goes to its corner's arc") {
  // stadium-points (tracks/examples/): its 21-degree bend at (100, 70)
  // would count as straight, its point says curve; the 53-degree corner at
  // (160, 0) says straight.
  const pitwall::proto::Track spec = parse_track(R"(name: "q"
corner_radius: 18
centre_points { x: 0 y: 0 }
centre_points { x: 160 y: 0 lane_rule: LANE_RULE_STRAIGHT }
centre_points { x: 190 y: 40 radius: 25 }
centre_points { x: 150 y: 80 }
centre_points { x: 100 y: 70 radius: 40 lane_rule: LANE_RULE_CURVE }
centre_points { x: 40 y: 80 }
centre_points { x: -20 y: 40 radius: 12 })");
  const Track t = Track::from_proto(spec);
  const std::vector<bool> s = pitwall::straight_for_lanes(t.spec());
  int forced_curve = 0, forced_straight = 0;
  for (int i = 0; i < t.spec().segments_size(); ++i) {
    if (!t.spec().segments(i).has_arc()) continue;
    const auto& arc = t.spec().segments(i).arc();
    if (arc.lane_rule() == pitwall::proto::LANE_RULE_CURVE) {
      ++forced_curve;
      CHECK(arc.angle_deg() == doctest::Approx(-20.8).epsilon(1e-2));
      CHECK_FALSE(s[static_cast<size_t>(i)]);
    }
    if (arc.lane_rule() == pitwall::proto::LANE_RULE_STRAIGHT) {
      ++forced_straight;
      CHECK(std::abs(arc.angle_deg()) > 30.0);
      CHECK(s[static_cast<size_t>(i)]);
    }
  }
  CHECK(forced_curve == 1);
  CHECK(forced_straight == 1);
}

TEST_CASE("examples: the hand-made variants load, close and differ from hairpin-490 as their names say") {
  const std::string dir = std::string(PITWALL_SOURCE_DIR) + "/tracks/examples/variants/";
  const auto load = [&](const std::string& name) {
    const Track t = Track::load(dir + name + ".track");
    CHECK(t.name() == name);
    check_closes(t);
    return t;
  };
  const double lap = 488.811;
  CHECK(load("hairpin-490-narrow").width() == 8.0);
  CHECK(load("hairpin-490-two-lanes").num_lanes() == 2);
  CHECK(load("hairpin-490-three-lanes").lane_offset(1) == 0.0);
  CHECK(load("hairpin-490-six-lanes").num_lanes() == 6);
  CHECK(load("hairpin-490-wide").width() == 12.0);
  const Track cw = load("hairpin-490-clockwise");
  CHECK(cw.length() == doctest::Approx(lap).epsilon(1e-5));
  CHECK(cw.spec().segments(1).arc().angle_deg() == -180.0);
  // 33 and 100 checkpoints where hairpin-490 has 48.
  CHECK(load("hairpin-490-sparse").num_checkpoints() == 33);
  CHECK(load("hairpin-490-dense").num_checkpoints() == 100);
  for (int limit = 0; limit <= 2; ++limit)
    CHECK(load("hairpin-490-limit-" + std::to_string(limit)).lane_change_limit() == limit);
  CHECK(load("hairpin-490-needle").spec().segments(1).arc().radius() == 6.2);
  CHECK(load("tight-304").length() == doctest::Approx(303.956).epsilon(1e-5));
  CHECK(load("long-1236").length() == doctest::Approx(1236.052).epsilon(1e-5));
}
