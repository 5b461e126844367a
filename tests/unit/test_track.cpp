// Track model: geometry, checkpoints, lanes, the paper's p / q / z / y, the
// shipped track files and the validation errors. Expected values are worked
// out by hand in the comments.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "common/track.h"
#include "tests/unit/track_text.h"
#include "tests/unit/scratch_dir.h"

using pitwall::SectionType;
using pitwall::Track;
using pitwall::TrackError;

namespace {

using pitwall::test::contains;
using pitwall::test::notch_track;
using pitwall::test::parse_track;
using pitwall::test::track_error;

constexpr double kPi = std::numbers::pi;
const std::string kTracks = std::string(PITWALL_SOURCE_DIR) + "/tracks/";

Track load(const std::string& name) { return Track::load(kTracks + name + ".track"); }

std::string bad_track_path() { return (pitwall::test::scratch_dir("pitwall-test-track") / "bad.track").string(); }

std::string error_of_file(const std::string& text) {
  const auto path = bad_track_path();
  {
    std::ofstream out(path);
    out << text;
  }
  std::string msg;
  try {
    Track::load(path);
  } catch (const TrackError& e) {
    msg = e.what();
  }
  std::filesystem::remove(path);
  return msg;
}

// A small CCW oval written inline: straights 60/20, left corners of centre radius 20.
std::string oval_text(double first_straight = 60.0, const std::string& extra = "") {
  return "name: \"t\"\n" + extra + "segments { straight { length: " + std::to_string(first_straight) +
         " } }\n"
         "segments { arc { radius: 20 angle_deg: 90 } }\n"
         "segments { straight { length: 20 } }\n"
         "segments { arc { radius: 20 angle_deg: 90 } }\n"
         "segments { straight { length: 60 } }\n"
         "segments { arc { radius: 20 angle_deg: 90 } }\n"
         "segments { straight { length: 20 } }\n"
         "segments { arc { radius: 20 angle_deg: 90 } }\n";
}

}  // namespace

// Oval (CCW), start (0,0) heading east. Pieces:
//   straight 60  s [0, 60)            (0,0) -> (60,0)
//   arc R20 +90  s [60, 60+10pi)      centre (60,20), (60,0) -> (80,20)
//   straight 20  s [91.416, 111.416)  (80,20) -> (80,40)
//   arc          s [.., 142.832)      centre (60,40), -> (60,60)
//   straight 60  s [.., 202.832)      (60,60) -> (0,60), heading west
//   arc          s [.., 234.248)      centre (0,40), -> (-20,40)
//   straight 20  s [.., 254.248)      (-20,40) -> (-20,20)
//   arc          s [.., 285.664)      centre (0,20), -> (0,0)
TEST_CASE("oval: length, checkpoints and their geometry") {
  const Track t = load("oval");
  CHECK(t.name() == "oval");
  // 2 * 60 + 2 * 20 = 160 m of straights, four quarter circles of radius 20: 4 * 10 pi.
  CHECK(t.length() == doctest::Approx(160.0 + 40.0 * kPi));
  CHECK(t.width() == 10.0);
  CHECK(t.lane_change_limit() == 3);
  REQUIRE(t.num_checkpoints() == 24);
  int straight = 0, curve = 0;
  for (const auto& cp : t.checkpoints()) (cp.type == SectionType::Straight ? straight : curve)++;
  CHECK(straight == 16);  // 6 + 2 + 6 + 2
  CHECK(curve == 8);      // 4 corners * 2

  // Checkpoints 0-5 on the first straight, 10 m apart.
  for (int k = 0; k < 6; ++k) {
    CAPTURE(k);
    CHECK(t.checkpoint(k).s == doctest::Approx(10.0 * k));
    CHECK(t.checkpoint(k).length == doctest::Approx(10.0));
    CHECK(t.checkpoint(k).centre.x() == doctest::Approx(10.0 * k));
    CHECK(t.checkpoint(k).centre.y() == doctest::Approx(0.0));
    CHECK(t.checkpoint(k).radius == 0.0);
    CHECK(t.checkpoint(k).angle == 0.0);
    CHECK(t.checkpoint(k).lane_radius == std::vector<double>{0, 0, 0, 0});
  }
  // Checkpoint 6 at the corner entry, 7 half way round (45 deg): s = 60 + 20 * pi/4 = 60 + 5 pi.
  const auto& c6 = t.checkpoint(6);
  CHECK(c6.s == doctest::Approx(60.0));
  CHECK(c6.type == SectionType::Curve);
  CHECK(c6.length == doctest::Approx(5.0 * kPi));
  CHECK(c6.angle == doctest::Approx(kPi / 4));
  CHECK(c6.radius == doctest::Approx(20.0));
  const auto& c7 = t.checkpoint(7);
  CHECK(c7.s == doctest::Approx(60.0 + 5.0 * kPi));
  // centre (60,20) + 20 * (sin 45, -cos 45) = (74.142, 5.858)
  CHECK(c7.centre.x() == doctest::Approx(60.0 + 20.0 * std::sqrt(0.5)));
  CHECK(c7.centre.y() == doctest::Approx(20.0 - 20.0 * std::sqrt(0.5)));
  CHECK(c7.tangent.x() == doctest::Approx(std::sqrt(0.5)));
  CHECK(c7.tangent.y() == doctest::Approx(std::sqrt(0.5)));
  CHECK(c7.normal.x() == doctest::Approx(-std::sqrt(0.5)));
  CHECK(c7.normal.y() == doctest::Approx(std::sqrt(0.5)));
  // Left turn: lane radius = 20 - offset: 20+3.5, 20+1.25, 20-1.25, 20-3.5.
  REQUIRE(c7.lane_radius.size() == 4);
  CHECK(c7.lane_radius[0] == doctest::Approx(23.5));
  CHECK(c7.lane_radius[1] == doctest::Approx(21.25));
  CHECK(c7.lane_radius[2] == doctest::Approx(18.75));
  CHECK(c7.lane_radius[3] == doctest::Approx(16.5));
  // Checkpoint 8: start of the 20 m straight at s = 60 + 10 pi, point (80, 20), heading north.
  CHECK(t.checkpoint(8).s == doctest::Approx(60.0 + 10.0 * kPi));
  CHECK(t.checkpoint(8).centre.x() == doctest::Approx(80.0));
  CHECK(t.checkpoint(8).centre.y() == doctest::Approx(20.0));
  CHECK(t.checkpoint(8).tangent.y() == doctest::Approx(1.0));
  CHECK(t.checkpoint(9).s == doctest::Approx(70.0 + 10.0 * kPi));
  // Checkpoint 12: start of the back straight at s = 80 + 20 pi, point (60, 60).
  CHECK(t.checkpoint(12).s == doctest::Approx(80.0 + 20.0 * kPi));
  CHECK(t.checkpoint(12).centre.x() == doctest::Approx(60.0));
  CHECK(t.checkpoint(12).centre.y() == doctest::Approx(60.0));
  // Checkpoint 23: last, half way round the final corner: s = 160 + 35 pi.
  CHECK(t.checkpoint(23).s == doctest::Approx(160.0 + 35.0 * kPi));
  // checkpoint(k) is modular.
  CHECK(t.checkpoint(24).index == 0);
  CHECK(t.checkpoint(-1).index == 23);
  // Sum of the section lengths is the lap; sum of angles one full left turn.
  double len = 0, ang = 0;
  for (const auto& cp : t.checkpoints()) {
    len += cp.length;
    ang += cp.angle;
  }
  CHECK(len == doctest::Approx(t.length()));
  CHECK(ang == doctest::Approx(2.0 * kPi));
}

TEST_CASE("oval: default lanes are the paper's") {
  const Track t = load("oval");
  REQUIRE(t.num_lanes() == 4);
  CHECK(t.lane_offsets() == std::vector<double>{-3.5, -1.25, 1.25, 3.5});
  CHECK(t.lane_distance(0, 3) == doctest::Approx(7.0));   // 3.5 - (-3.5)
  CHECK(t.lane_distance(1, 2) == doctest::Approx(2.5));   // 1.25 - (-1.25)
  CHECK(t.lane_distance(2, 0) == doctest::Approx(4.75));  // 1.25 - (-3.5)
}

TEST_CASE("oval: centre, heading, curvature, point, radius_at") {
  const Track t = load("oval");
  const double L = t.length();
  // On the first straight.
  CHECK(t.centre(30).x() == doctest::Approx(30.0));
  CHECK(t.centre(30).y() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(t.heading(30) == doctest::Approx(0.0));
  CHECK(t.curvature(30) == 0.0);
  CHECK(t.radius_at(30, 3.5) == 0.0);
  // point(s, +3.5) is 3.5 m to the left (north) on the first straight.
  CHECK(t.point(30, 3.5).x() == doctest::Approx(30.0));
  CHECK(t.point(30, 3.5).y() == doctest::Approx(3.5));
  CHECK(t.point(30, -2).y() == doctest::Approx(-2.0));
  // End of the first corner: s = 60 + 10 pi -> (80, 20), heading pi/2.
  CHECK(t.centre(60 + 10 * kPi).x() == doctest::Approx(80.0));
  CHECK(t.centre(60 + 10 * kPi).y() == doctest::Approx(20.0));
  CHECK(t.heading(60 + 10 * kPi + 5) == doctest::Approx(kPi / 2));
  // Inside the corner: curvature 1/20, radius at offset o = 20 - o.
  CHECK(t.curvature(70) == doctest::Approx(0.05));
  CHECK(t.radius_at(70, 3.5) == doctest::Approx(16.5));
  CHECK(t.radius_at(70, -3.5) == doctest::Approx(23.5));
  CHECK(t.radius_at(70, 0) == doctest::Approx(20.0));
  // A point on the corner at s = 60 + 5 pi (45 deg), offset 2 (inside): radius 18 from (60,20).
  const Eigen::Vector2d q = t.point(60 + 5 * kPi, 2.0);
  CHECK(q.x() == doctest::Approx(60.0 + 18.0 * std::sqrt(0.5)));
  CHECK(q.y() == doctest::Approx(20.0 - 18.0 * std::sqrt(0.5)));
  // Back straight heads west (pi; either sign).
  CHECK(std::abs(t.heading(170)) == doctest::Approx(kPi));
  // Last straight s [140 + 30 pi, 160 + 30 pi) from (-20,40) heading south: 10 m in -> (-20, 30).
  CHECK(t.centre(150 + 30 * kPi).x() == doctest::Approx(-20.0));
  CHECK(t.centre(150 + 30 * kPi).y() == doctest::Approx(30.0));
  CHECK(t.heading(150 + 30 * kPi) == doctest::Approx(-kPi / 2));
  // Wrapping: s = L + 30 is s = 30; s = -10 is on the last corner, 10 m before the line.
  CHECK(t.centre(L + 30).x() == doctest::Approx(30.0));
  // 10 m before the line on the last corner (centre (0,20), R 20): angle 10/20 rad before the bottom.
  CHECK(t.centre(-10).x() == doctest::Approx(-20.0 * std::sin(0.5)));
  CHECK(t.centre(-10).y() == doctest::Approx(20.0 - 20.0 * std::cos(0.5)));
}

TEST_CASE("oval-cw: right corners, lane radius R + offset") {
  const Track t = load("oval-cw");
  CHECK(t.length() == doctest::Approx(160.0 + 40.0 * kPi));
  REQUIRE(t.num_checkpoints() == 24);
  // First corner turns right: centre (60,-20); checkpoint 7 at (60 + 20 sin45, -20 + 20 cos45).
  const auto& c7 = t.checkpoint(7);
  CHECK(c7.angle == doctest::Approx(-kPi / 4));
  CHECK(c7.centre.x() == doctest::Approx(60.0 + 20.0 * std::sqrt(0.5)));
  CHECK(c7.centre.y() == doctest::Approx(-20.0 + 20.0 * std::sqrt(0.5)));
  // Right turn: the left lanes are outside: radius 20 + offset.
  CHECK(c7.lane_radius[0] == doctest::Approx(16.5));
  CHECK(c7.lane_radius[3] == doctest::Approx(23.5));
  CHECK(t.curvature(70) == doctest::Approx(-0.05));
  CHECK(t.radius_at(70, 3.5) == doctest::Approx(23.5));
  CHECK(t.radius_at(70, -3.5) == doctest::Approx(16.5));
  double ang = 0;
  for (const auto& cp : t.checkpoints()) ang += cp.angle;
  CHECK(ang == doctest::Approx(-2.0 * kPi));
}

TEST_CASE("project: round trip point -> project on straights and arcs") {
  const Track t = load("oval");
  const double L = t.length();
  for (double s :
       {0.0, 5.0, 30.0, 59.9, 60.0, 61.0, 70.0, 75.7, 91.0, 100.0, 130.0, 170.0, 220.0, 250.0, 270.0, L - 0.01}) {
    for (double o : {-4.9, -3.5, -1.25, 0.0, 1.25, 3.5, 4.9}) {
      CAPTURE(s);
      CAPTURE(o);
      const auto tp = t.project(t.point(s, o));
      CHECK(t.signed_gap(s, tp.s) == doctest::Approx(0.0).epsilon(1e-9).scale(1.0));
      CHECK(tp.offset == doctest::Approx(o).epsilon(1e-9).scale(1.0));
      CHECK(std::abs(std::remainder(tp.heading - t.heading(s), 2 * kPi)) < 1e-9);
      const auto th = t.project(t.point(s, o), s + 3.0);  // windowed
      CHECK(t.signed_gap(s, th.s) == doctest::Approx(0.0).epsilon(1e-9).scale(1.0));
      CHECK(th.offset == doctest::Approx(o).epsilon(1e-9).scale(1.0));
    }
  }
}

TEST_CASE("project: q is the distance to the centre line, sign is the side") {
  const Track t = load("oval");
  // (30, 4): 4 m left of the first straight.
  auto tp = t.project({30, 4});
  CHECK(tp.s == doctest::Approx(30.0));
  CHECK(tp.offset == doctest::Approx(4.0));
  // (30, -7): 7 m right, outside the track (q = 7 > w/2).
  tp = t.project({30, -7});
  CHECK(tp.offset == doctest::Approx(-7.0));
  // Inside the first corner at (60,20) + 15 * (sin 30deg, -cos 30deg): on the corner's
  // radius at 30 deg, i.e. s = 60 + 20 * pi/6, offset +5 (left/inside).
  tp = t.project({60 + 15 * 0.5, 20 - 15 * std::sqrt(3.0) / 2});
  CHECK(tp.s == doctest::Approx(60 + 20 * kPi / 6));
  CHECK(tp.offset == doctest::Approx(5.0));
  // Outside the corner beyond the arc's end clamps to the nearest piece: (85, 30) is 5 m right
  // of the second straight (x = 80) at s = 91.416 + 10.
  tp = t.project({85, 30});
  CHECK(tp.s == doctest::Approx(70 + 10 * kPi));
  CHECK(tp.offset == doctest::Approx(-5.0));
}

TEST_CASE("project: a hint keeps the answer on the near part of the track") {
  const Track t = load("oval");
  // (30, 25) is 25 m north of the first straight and 35 m south of the back straight.
  const Eigen::Vector2d p(30, 25);
  const auto global = t.project(p);
  CHECK(global.s == doctest::Approx(30.0));
  CHECK(global.offset == doctest::Approx(25.0));
  // The back straight passes x = 30 at s = 80 + 20 pi + 30 (from (60,60) heading west).
  const double s_back = 110 + 20 * kPi;
  const auto near = t.project(p, s_back + 4.0, 15.0);
  CHECK(near.s == doctest::Approx(s_back));
  CHECK(near.offset == doctest::Approx(35.0));  // heading west, left is south
  // The window wraps around the start line: hint at s = L - 2 searches [L-17, 13).
  const auto wrapped = t.project({5, 1}, t.length() - 2.0);
  CHECK(wrapped.s == doctest::Approx(5.0));
  CHECK(wrapped.offset == doctest::Approx(1.0));
  const auto wrapped2 = t.project(t.point(t.length() - 3.0, -1.0), 4.0);
  CHECK(t.signed_gap(wrapped2.s, t.length() - 3.0) == doctest::Approx(0.0).scale(1.0));
  CHECK(wrapped2.offset == doctest::Approx(-1.0));
}

TEST_CASE("p: checkpoint_at at and between checkpoints") {
  const Track t = load("oval");
  const double L = t.length();
  CHECK(t.checkpoint_at(0.0) == 0);
  CHECK(t.checkpoint_at(9.99) == 0);
  CHECK(t.checkpoint_at(10.0) == 1);
  CHECK(t.checkpoint_at(55.0) == 5);
  CHECK(t.checkpoint_at(60.0) == 6);  // corner entry
  CHECK(t.checkpoint_at(60.0 + 5 * kPi - 0.01) == 6);
  CHECK(t.checkpoint_at(t.checkpoint(7).s) == 7);  // exactly at a checkpoint
  CHECK(t.checkpoint_at(60.0 + 5 * kPi + 0.01) == 7);
  CHECK(t.checkpoint_at(60.0 + 10 * kPi + 0.01) == 8);
  for (int k = 0; k < t.num_checkpoints(); ++k) {
    CAPTURE(k);
    CHECK(t.checkpoint_at(t.checkpoint(k).s) == k);
    CHECK(t.checkpoint_at(t.checkpoint(k).s + 0.5 * t.checkpoint(k).length) == k);
  }
  CHECK(t.checkpoint_at(L - 0.01) == 23);
  CHECK(t.checkpoint_at(L) == 0);      // wraps
  CHECK(t.checkpoint_at(-1.0) == 23);  // 1 m before the line
  CHECK(t.checkpoint_at(L + 15.0) == 1);
}

TEST_CASE("z: lane_at at and near lane boundaries") {
  const Track t = load("oval");
  // Lane centres -3.5, -1.25, 1.25, 3.5; boundaries at the midpoints -2.375, 0, 2.375.
  CHECK(t.lane_at(-3.5) == 0);
  CHECK(t.lane_at(-9.0) == 0);
  CHECK(t.lane_at(-2.38) == 0);
  CHECK(t.lane_at(-2.37) == 1);
  CHECK(t.lane_at(-1.25) == 1);
  CHECK(t.lane_at(-0.01) == 1);
  CHECK(t.lane_at(0.01) == 2);
  CHECK(t.lane_at(2.37) == 2);
  CHECK(t.lane_at(2.38) == 3);
  CHECK(t.lane_at(3.5) == 3);
  CHECK(t.lane_at(9.0) == 3);
  for (int lane = 0; lane < t.num_lanes(); ++lane) CHECK(t.lane_at(t.lane_offset(lane)) == lane);
}

TEST_CASE("y: is_straight per checkpoint") {
  const Track t = load("oval");
  for (int k = 0; k <= 5; ++k) CHECK(t.is_straight(k));
  CHECK_FALSE(t.is_straight(6));
  CHECK_FALSE(t.is_straight(7));
  CHECK(t.is_straight(8));
  CHECK(t.is_straight(9));
  CHECK_FALSE(t.is_straight(10));
  CHECK(t.is_straight(12));
  CHECK(t.is_straight(17));
  CHECK_FALSE(t.is_straight(23));
  CHECK(t.is_straight(24));        // = checkpoint 0
  CHECK_FALSE(t.is_straight(-1));  // = checkpoint 23
}

TEST_CASE("wrap, forward_distance and signed_gap across the start line") {
  const Track t = load("oval");
  const double L = t.length();  // 285.664
  CHECK(t.wrap(-1.0) == doctest::Approx(L - 1.0));
  CHECK(t.wrap(L + 2.0) == doctest::Approx(2.0));
  CHECK(t.wrap(3 * L + 2.0) == doctest::Approx(2.0));
  CHECK(t.wrap(L) == 0.0);
  CHECK(t.wrap(5.0) == 5.0);
  // From s = 280 to s = 5 across the line: 5 + (L - 280) = 10.664.
  CHECK(t.forward_distance(280, 5) == doctest::Approx(L - 275.0));
  CHECK(t.forward_distance(5, 280) == doctest::Approx(275.0));
  CHECK(t.signed_gap(280, 5) == doctest::Approx(L - 275.0));     // b is ahead of a
  CHECK(t.signed_gap(5, 280) == doctest::Approx(-(L - 275.0)));  // b is behind
  CHECK(t.signed_gap(10, 30) == doctest::Approx(20.0));
  CHECK(t.signed_gap(30, 10) == doctest::Approx(-20.0));
  // Half a lap: the range is [-L/2, L/2).
  CHECK(t.signed_gap(0, L / 2) == doctest::Approx(-L / 2));
}

TEST_CASE("polyline: walls at +-width/2") {
  const Track t = load("oval");
  const auto wall = t.polyline(5.0, 0.5);
  // Pieces: 60 m -> 120 samples, 20 m -> 40, each corner 10 pi = 31.4 m -> ceil(62.8) = 63.
  CHECK(wall.size() == 2 * 120 + 2 * 40 + 4 * 63);
  CHECK(wall.front().x() == doctest::Approx(0.0));
  CHECK(wall.front().y() == doctest::Approx(5.0));
  for (const auto& p : wall) CHECK(t.project(p).offset == doctest::Approx(5.0));
  const auto right = t.polyline(-5.0, 2.0);
  for (const auto& p : right) CHECK(t.project(p).offset == doctest::Approx(-5.0));
}

// An oval of four 90-degree corners: its length, checkpoints (all, on
// straights) and the first corner's start and centre-line radius.
static void check_oval(const Track& t, double length, int checkpoints, int straights, int first_corner, double corner_s,
                       double radius) {
  CHECK(t.length() == doctest::Approx(length));
  REQUIRE(t.num_checkpoints() == checkpoints);
  int straight = 0;
  for (const auto& cp : t.checkpoints()) straight += cp.type == SectionType::Straight;
  CHECK(straight == straights);
  CHECK(t.checkpoint(first_corner).s == doctest::Approx(corner_s));
  CHECK(t.checkpoint(first_corner).radius == doctest::Approx(radius));
}

TEST_CASE("large ovals") {
  for (const char* name : {"oval-large", "oval-large-cw"}) {
    CAPTURE(name);
    const Track t = load(name);
    // 2*100 + 2*40 + 4 * 30 pi/2; 10+4+10+4 straight checkpoints; each corner
    // of 15 pi = 47.1 m gets ceil(47.1 / 20) = 3 curve checkpoints (the 45-degree
    // rule's 2 would lie 23.6 m apart, beyond curve_spacing).
    check_oval(t, 280.0 + 60.0 * kPi, 40, 28, 10, 100.0, 30.0);
    CHECK(t.checkpoint(11).s - t.checkpoint(10).s == doctest::Approx(5.0 * kPi));
    CHECK(t.lane_change_limit() == 3);
  }
}

TEST_CASE("small ovals: sharp corners of inside radius 2 m (training)") {
  for (const char* name : {"oval-small", "oval-small-cw"}) {
    CAPTURE(name);
    const Track t = load(name);
    // 2*40 + 2*20 + 4 * 7 pi/2; 4+2+4+2 straight + 8 curve checkpoints.
    check_oval(t, 120.0 + 14.0 * kPi, 20, 12, 4, 40.0, 7.0);
    // The inside wall turns at 2 m: the inner lane's radius is 7 - 3.5.
    CHECK(t.checkpoint(4).lane_radius.front() + t.checkpoint(4).lane_radius.back() == doctest::Approx(14.0));
  }
}

TEST_CASE("tight ovals: the complex track's tightest corner, twice in 10 m (training)") {
  const Track complex = load("complex");
  for (const char* name : {"oval-tight", "oval-tight-cw"}) {
    CAPTURE(name);
    const Track t = load(name);
    // 2*40 + 2*10 + 4 * 6 pi/2; 4+1+4+1 straight + 4 curve checkpoints.
    check_oval(t, 100.0 + 12.0 * kPi, 14, 10, 4, 40.0, 6.0);
    CHECK(std::abs(t.checkpoint(4).angle) == doctest::Approx(kPi / 2));
    // The same corner as the complex track's tight ones (centre radius 6, one checkpoint).
    CHECK(complex.checkpoint(33).radius == doctest::Approx(t.checkpoint(4).radius));
    CHECK(std::abs(complex.checkpoint(33).angle) == doctest::Approx(std::abs(t.checkpoint(4).angle)));
  }
}

TEST_CASE("arcs: one checkpoint per 45 degrees begun, at most curve_spacing apart") {
  // A circle: a 130-degree arc under test and the closing 230 degrees with 9 checkpoints.
  const auto counts = [](const std::string& radius, const std::string& extra = "", const std::string& own = "") {
    const Track t = Track::from_proto(
        parse_track("name: \"circle\"\n" + extra + "segments { arc { radius: " + radius + " angle_deg: 130 " + own +
                    " } }\nsegments { arc { radius: " + radius + " angle_deg: 230 checkpoints: 9 } }\n"));
    return t.num_checkpoints() - 9;
  };
  // 130 deg at r 40: 90.8 m. By angle ceil(130 / 45) = 3 (30.3 m apart); by
  // length ceil(90.8 / 20) = 5 (18.2 m apart): 5.
  CHECK(counts("40") == 5);
  // At r 10 (22.7 m) the angle rule's 3 are 7.6 m apart: 3.
  CHECK(counts("10") == 3);
  // curve_spacing 1000: the angle rule alone; 15 m: ceil(90.8 / 15) = 7.
  CHECK(counts("40", "curve_spacing: 1000\n") == 3);
  CHECK(counts("40", "curve_spacing: 15\n") == 7);
  // A piece's own count wins.
  CHECK(counts("40", "", "checkpoints: 2") == 2);
}

TEST_CASE("complex: the paper's checkpoint counts and a closed clockwise loop") {
  const Track t = load("complex");
  CHECK(t.name() == "complex");
  CHECK(t.lane_change_limit() == 4);
  REQUIRE(t.num_checkpoints() == 41);
  int straight = 0, curve = 0, large = 0, medium = 0, tight = 0, sbend = 0, sixteen = 0;
  double ang = 0, straight_len = 0;
  for (const auto& cp : t.checkpoints()) {
    ang += cp.angle;
    if (cp.type == SectionType::Straight) {
      ++straight;
      straight_len += cp.length;
      CHECK((cp.length == doctest::Approx(10.0) || cp.length == doctest::Approx(16.0)));
      sixteen += cp.length == doctest::Approx(16.0);
      continue;
    }
    ++curve;
    const double deg = std::abs(cp.angle) * 180.0 / kPi;
    if (cp.radius == 20.0) large += deg == doctest::Approx(45.0);   // inside radius 15
    if (cp.radius == 10.0) medium += deg == doctest::Approx(45.0);  // inside radius 5
    if (cp.radius == 6.0) tight += deg == doctest::Approx(90.0);    // inside radius 1
    if (cp.radius == 12.0) sbend += deg == doctest::Approx(70.0) || deg == doctest::Approx(80.0);
  }
  CHECK(straight == 16);
  CHECK(curve == 25);
  CHECK(large == 8);   // 4 corners x 2
  CHECK(medium == 6);  // 3 corners x 2
  CHECK(tight == 3);
  CHECK(sbend == 8);  // 4 S-bends x (left + right)
  CHECK(sixteen == 2);
  CHECK(straight_len == doctest::Approx(172.0));  // 14 * 10 + 2 * 16
  CHECK(ang == doctest::Approx(-2.0 * kPi));      // clockwise
  // 172 m straight + arcs: large 4 * 10 pi, medium 3 * 5 pi, tight 3 * 3 pi,
  // S-bends 4 * 12 * (70 + 80) deg * 2 / 2 = 40 pi -> 104 pi.
  CHECK(t.length() == doctest::Approx(172.0 + 104.0 * kPi));
  // The grid needs a straight at s = 0 and s = 10.
  CHECK(t.is_straight(0));
  CHECK(t.is_straight(1));
  CHECK(t.checkpoint(1).s == doctest::Approx(10.0));
}

TEST_CASE("every shipped track loads, closes and round-trips project") {
  for (const auto& entry : std::filesystem::directory_iterator(kTracks)) {
    if (entry.path().extension() != ".track") continue;
    const std::string path = entry.path().string();
    CAPTURE(path);
    Track t = Track::load(path);  // the loader checks closure and walls
    CHECK(t.centre(t.length() - 1e-9).x() == doctest::Approx(t.centre(0).x()).epsilon(1e-6));
    CHECK(t.centre(t.length() - 1e-9).y() == doctest::Approx(t.centre(0).y()).epsilon(1e-6));
    CHECK(t.num_lanes() == 4);
    for (double s = 0.3; s < t.length(); s += 1.7) {
      for (int lane = 0; lane < t.num_lanes(); ++lane) {
        const double o = t.lane_offset(lane);
        const auto a = t.project(t.point(s, o));
        const auto b = t.project(t.point(s, o), s - 2.0);
        CAPTURE(s);
        CAPTURE(o);
        CHECK(std::abs(t.signed_gap(a.s, s)) < 1e-6);
        CHECK(std::abs(t.signed_gap(b.s, s)) < 1e-6);
        CHECK(t.lane_at(a.offset) == lane);
        CHECK(t.checkpoint_at(a.s) == t.checkpoint_at(s));
      }
    }
    // Ovals 14 (tight), 20 (small), 24 (the paper's), 40 (large), 104 (long)
    // checkpoints, complex 41, long-straight 42.
    const int n = t.num_checkpoints();
    CHECK((n == 14 || n == 20 || n == 24 || n == 40 || n == 41 || n == 42 || n == 104));
  }
}

TEST_CASE("errors name the field") {
  // Baseline: the inline oval is valid.
  CHECK(track_error(oval_text()) == "");

  CHECK(track_error("segments { straight { length: 10 } }") == "name: required");
  CHECK(contains(track_error("name: \"\"\n" + oval_text().substr(10)), "name: required"));

  // Radius 4 on a 10 m wide track.
  std::string bad = oval_text();
  bad.replace(bad.find("radius: 20"), 10, "radius: 4");
  CHECK(track_error(bad) == "segments[1].arc.radius: 4 must exceed half the track width (5)");

  // First straight 63 m instead of 60: the loop ends 3 m past the start.
  CHECK(track_error(oval_text(63.0)) == "segments: centre line does not close: ends 3 m from the start");

  // Lanes outside the width / not increasing.
  CHECK(contains(track_error(oval_text(60, "lane_offsets: [-3, 6]\n")), "lane_offsets[1]: 6"));
  CHECK(contains(track_error(oval_text(60, "lane_offsets: [-6, 1]\n")), "lane_offsets[0]: -6"));
  CHECK(contains(track_error(oval_text(60, "lane_offsets: [-1, 2, 2]\n")), "lane_offsets[2]: 2 must be greater"));
  CHECK(track_error(oval_text(60, "lane_offsets: [-2, 2]\n")) == "");

  CHECK(contains(track_error(oval_text(60, "width: -1\n")), "width: -1"));
  CHECK(contains(track_error("name: \"x\"\nsegments { straight { length: -5 } }"), "segments[0].straight.length: -5"));
  CHECK(contains(track_error("name: \"x\"\nsegments { }"), "segments[0]: must be a straight or an arc"));
  CHECK(contains(track_error("name: \"x\"\nsegments { arc { angle_deg: 90 } }"), "segments[0].arc.radius: required"));
  CHECK(
      contains(track_error("name: \"x\"\nsegments { arc { radius: 20 angle_deg: 0 } }"), "segments[0].arc.angle_deg"));
  CHECK(contains(track_error("name: \"x\""), "segments:"));

  // Heading closes but position does not when the corners are wrong: four 90 deg
  // corners of radius 20 with one straight shortened is already covered; here the
  // heading is off by 90 deg.
  CHECK(contains(track_error("name: \"x\"\nsegments { arc { radius: 20 angle_deg: 270 } }\n"),
                 "segments: centre line does not close"));
}

TEST_CASE("errors: walls that cross") {
  // CCW box 100 x 60 with a notch from the top whose hairpin (lowest point y = 5) comes
  // within 5 m of the first straight (y = 0): the walls overlap.
  //  (10,0) -> (100,0) -> (110,10) -> (110,50) -> (100,60) -> (80,60) -> (70,50)
  //  -> (70,15) -> hairpin around (60,15) -> (50,15) -> (50,50) -> (40,60) -> (10,60)
  //  -> (0,50) -> (0,10) -> (10,0). Net turning 6 * 90 - 2 * 90 = 360.
  const std::string err = track_error(notch_track("35"));
  CHECK(contains(err, "segments: "));
  CHECK(contains(err, "crosses"));
  // A shallow notch (hairpin bottom at y = 25) is fine.
  CHECK(track_error(notch_track("15")) == "");
}

TEST_CASE("load: file errors name the path, syntax errors the line") {
  const std::string missing = "/nonexistent/dir/nope.track";
  try {
    Track::load(missing);
    FAIL("no error");
  } catch (const TrackError& e) {
    CHECK(contains(e.what(), missing));
  }
  // Syntax error on line 3.
  const std::string msg = error_of_file("name: \"x\"\nwidth: 10\nwidth: ten\n");
  CHECK(contains(msg, bad_track_path() + ":3:"));
  // Validation errors from a file carry the path too.
  const std::string msg2 = error_of_file("width: 10\n");
  CHECK(contains(msg2, bad_track_path() + ": name: required"));
}
