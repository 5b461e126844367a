// The track as published on the track topic (common/track_info.h), checked
// on the paper's oval against values worked out by hand (see test_track.cpp
// for the oval's pieces).
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "common/track_info.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

namespace {

constexpr double kPi = std::numbers::pi;
const std::string kTracks = std::string(PITWALL_SOURCE_DIR) + "/tracks/";

double distance(const proto::Point& a, const proto::Point& b) { return std::hypot(a.x() - b.x(), a.y() - b.y()); }

}  // namespace

TEST_CASE("track info of the oval: size, lanes and checkpoints") {
  const Track track = Track::load(kTracks + "oval.track");
  const auto info = make_track_info(track, proto::RaceConfig{}, nullptr);
  CHECK(info.spec().name() == "oval");
  CHECK(info.length() == doctest::Approx(160.0 + 40.0 * kPi));
  CHECK(info.width() == 10.0);
  // Four lanes across 10 m: centres 1.25 m from the middle and 3.5 m (lane 0 on the right).
  REQUIRE(info.lane_offsets_size() == 4);
  CHECK(info.lane_offsets(0) == doctest::Approx(-3.5));
  CHECK(info.lane_offsets(1) == doctest::Approx(-1.25));
  CHECK(info.lane_offsets(2) == doctest::Approx(1.25));
  CHECK(info.lane_offsets(3) == doctest::Approx(3.5));
  CHECK(info.lane_change_limit() == 3);
  REQUIRE(info.checkpoints_size() == 24);
  for (int k = 0; k < 6; ++k) {  // the first straight: every 10 m heading east
    CAPTURE(k);
    const auto& c = info.checkpoints(k);
    CHECK(c.index() == static_cast<uint32_t>(k));
    CHECK(c.s() == doctest::Approx(10.0 * k));
    CHECK(c.x() == doctest::Approx(10.0 * k));
    CHECK(c.y() == doctest::Approx(0.0));
    CHECK(c.heading() == doctest::Approx(0.0));
    CHECK(c.straight());
    CHECK(c.length() == doctest::Approx(10.0));
    CHECK(c.radius() == 0.0);
  }
  // 7: half way round the first corner (centre (60, 20), radius 20), heading 45 degrees.
  const auto& c7 = info.checkpoints(7);
  CHECK(c7.s() == doctest::Approx(60.0 + 5.0 * kPi));
  CHECK(c7.x() == doctest::Approx(60.0 + 20.0 * std::sqrt(0.5)));
  CHECK(c7.y() == doctest::Approx(20.0 - 20.0 * std::sqrt(0.5)));
  CHECK(c7.heading() == doctest::Approx(kPi / 4));
  CHECK_FALSE(c7.straight());
  CHECK(c7.radius() == doctest::Approx(20.0));
  CHECK(c7.angle() == doctest::Approx(kPi / 4));
  REQUIRE(c7.lane_radius_size() == 4);
  CHECK(c7.lane_radius(0) == doctest::Approx(23.5));
  CHECK(c7.lane_radius(3) == doctest::Approx(16.5));
  // 12: the start of the back straight at (60, 60), heading west.
  const auto& c12 = info.checkpoints(12);
  CHECK(c12.x() == doctest::Approx(60.0));
  CHECK(c12.y() == doctest::Approx(60.0));
  CHECK(std::abs(c12.heading()) == doctest::Approx(kPi));
  CHECK(c12.straight());
}

TEST_CASE("track info of the oval: centre line and walls every metre at most") {
  const Track track = Track::load(kTracks + "oval.track");
  const auto info = make_track_info(track, proto::RaceConfig{}, nullptr);
  // Pieces of 60, 10 pi, 20, 10 pi, ... metres: 60 + 32 + 20 + 32 samples, twice.
  CHECK(info.centre_size() == 288);
  REQUIRE(info.left_wall_size() == info.centre_size());
  REQUIRE(info.right_wall_size() == info.centre_size());
  for (int i = 0; i < info.centre_size(); ++i) {
    CAPTURE(i);
    const auto& next = info.centre((i + 1) % info.centre_size());
    CHECK(distance(info.centre(i), next) <= 1.0 + 1e-9);
    CHECK(distance(info.centre(i), next) > 0.95);
    CHECK(distance(info.centre(i), info.left_wall(i)) == doctest::Approx(5.0));
    CHECK(distance(info.centre(i), info.right_wall(i)) == doctest::Approx(5.0));
  }
  // Start (0, 0) heading east: the left wall is north of it.
  CHECK(info.left_wall(0).y() == doctest::Approx(5.0));
  CHECK(info.right_wall(0).y() == doctest::Approx(-5.0));
}

TEST_CASE("track info: the race's lane-change limit overrides the track's") {
  const Track track = Track::load(kTracks + "oval.track");
  proto::RaceConfig config;
  config.mutable_rules()->set_lane_change_limit(5);
  CHECK(make_track_info(track, config, nullptr).lane_change_limit() == 5);
  config.mutable_rules()->set_lane_change_limit(0);  // set to 0 is a limit too, not "unset"
  CHECK(make_track_info(track, config, nullptr).lane_change_limit() == 0);
}

TEST_CASE("track info: the racing line beside the track, and none that does not fit") {
  const Track track = Track::load(kTracks + "oval.track");
  const auto line = racing_line_beside(kTracks + "oval.track", track);
  REQUIRE(line.has_value());
  const auto info = make_track_info(track, proto::RaceConfig{}, &*line);
  REQUIRE(info.racing_line().stations_size() == line->size());
  CHECK(info.racing_line().stations_size() > 250);
  CHECK(info.racing_line().stations(3).offset() == doctest::Approx(line->station(3).offset));
  CHECK(make_track_info(track, proto::RaceConfig{}, nullptr).racing_line().stations_size() == 0);
  // The small oval's line beside a copy of the oval: another length, not published.
  const auto dir = test::scratch_dir("pitwall-test-track-info");
  std::filesystem::copy_file(kTracks + "oval.track", dir / "oval.track",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(kTracks + "oval-small.raceline", dir / "oval.raceline",
                             std::filesystem::copy_options::overwrite_existing);
  CHECK_FALSE(racing_line_beside((dir / "oval.track").string(), track).has_value());
  std::filesystem::remove(dir / "oval.raceline");
  CHECK_FALSE(racing_line_beside((dir / "oval.track").string(), track).has_value());
  std::filesystem::remove_all(dir);
}
