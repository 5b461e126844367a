// Range checks of the files people write: every numeric field of a race
// config, a track and a tournament spec declares its range in the schema,
// and each hostile value is refused at load with the field named.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "common/config.h"
#include "common/limits.h"
#include "common/track.h"
#include "proto/tournament.pb.h"
#include "tools/tournament/schedule.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

namespace {

std::filesystem::path temp_dir() { return test::scratch_dir("pitwall-test-limits"); }

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = (temp_dir() / name).string();
  std::ofstream(path) << text;
  return path;
}

// The message of whatever `load` throws, "" when it loads.
std::string error_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

const std::string kOval = PITWALL_SOURCE_DIR "/tracks/oval.track";
const std::string kKart = "karts { id: 1 team: 1 controller: \"lane-follower\" }\n";

std::string config_error(const std::string& fields) {
  const std::string text = "track: \"" + kOval + "\"\n" + kKart + fields + "\n";
  return error_of([&] { load_race_config(write_temp("bad.race", text)); });
}

std::string track_error(const std::string& segments, const std::string& fields = "") {
  const std::string text = "name: \"bad\"\n" + fields + "\n" + segments + "\n";
  return error_of([&] { Track::load(write_temp("bad.track", text)); });
}

std::string spec_error(const std::string& fields) {
  const std::string text =
      "teams { name: \"a\" controller: \"lane-follower\" }\n"
      "teams { name: \"b\" controller: \"lane-follower\" }\n"
      "tracks { track: \"" +
      kOval + "\" }\n" + fields + "\n";
  return error_of([&] { tournament::load_spec(write_temp("bad.tournament", text)); });
}

struct Case {
  const char* value;  // the hostile text
  const char* field;  // the field the error must name
};

}  // namespace

TEST_CASE("every numeric field of a config, a track and a spec declares its range") {
  CHECK(fields_without_range(*proto::RaceConfig::descriptor()).empty());
  CHECK(fields_without_range(*proto::Track::descriptor()).empty());
  CHECK(fields_without_range(*proto::TournamentSpec::descriptor()).empty());
  for (const auto& f : fields_without_range(*proto::RaceConfig::descriptor())) MESSAGE("no range: " << f);
  // The checker itself sees a field without one.
  CHECK(!fields_without_range(*proto::Results::descriptor()).empty());
}

TEST_CASE("hostile race config values are refused with the field named") {
  REQUIRE(config_error("") == "");
  const Case cases[] = {
      {"physics { mass: 1e308 }", "physics.mass: 1e+308 is outside [1, 100000]"},
      {"physics { top_speed: 1e308 }", "physics.top_speed"},
      {"physics { wall_friction: -5 }", "physics.wall_friction: -5"},
      {"physics { initial_wear: nan }", "physics.initial_wear: nan"},
      {"timing { planner_hz: 1e-300 }", "timing.planner_hz"},
      {"timing { control_timeout_s: inf }", "timing.control_timeout_s: inf"},
      {"laps: 4294967295", "laps: 4.29497e+09 is outside [1, 1000]"},
      {"rules { points: [10, nan] }", "rules.points[1]: nan"},
      {"rules { points: 10 points: 7.5 } time_limit_s: -1", "time_limit_s: -1"},
      {"transport { domain: 300 }", "transport.domain"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.value);
    CHECK(config_error(c.value).find(c.field) != std::string::npos);
  }
}

// Text of `n` copies of `segment`.
std::string repeat(const std::string& segment, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += segment + "\n";
  return out;
}

// A 200 x 200 box (corners of radius 10) whose top edge dips in a 40 m wide
// notch down to y = -60, across the bottom straight: the notch's two legs
// (x = 80 and x = 120) cross the bottom straight (y = 0). Every wall sample
// sits on a multiple of 0.5 m from its piece's start, so each wall crossing
// (x = 75, 85, 115, 125; y = +-5) falls on a sample point of both walls.
const char* kCrossingOnSamples = R"(name: "notch-through"
start_x: 10
segments { straight { length: 180 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 180 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 60 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 240 } }
segments { arc { radius: 10 angle_deg: -90 } }
segments { straight { length: 20 } }
segments { arc { radius: 10 angle_deg: -90 } }
segments { straight { length: 240 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 60 } }
segments { arc { radius: 10 angle_deg: 90 } }
segments { straight { length: 180 } }
segments { arc { radius: 10 angle_deg: 90 } }
)";

TEST_CASE("hostile track files are refused with the field named") {
  // The issue's 360-byte track with 10 km sides.
  const std::string square =
      repeat("segments { straight { length: 10000 } }\nsegments { arc { radius: 10 angle_deg: 90 } }", 4);
  CHECK(square.size() < 360);
  const Case cases[] = {
      {square.c_str(), "segments[0].straight.length: 10000 is outside [0.01, 2000]"},
      // In range one by one, too long together (checked before anything is built).
      {"segments { straight { length: 2000 } }\n"
       "segments { arc { radius: 2000 angle_deg: 360 } }\n"
       "segments { arc { radius: 2000 angle_deg: -360 } }\n"
       "segments { arc { radius: 2000 angle_deg: 360 } }\n"
       "segments { arc { radius: 2000 angle_deg: 360 } }",
       "segments: the centre line is 52265.5 m long, at most 50000 m allowed"},
      {"segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1000 } }\n"
       "segments { straight { length: 10 checkpoints: 1 } }",
       "segments: 10001 checkpoints in all, at most 10000 allowed"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.value);
    CHECK(track_error(c.value).find(c.field) != std::string::npos);
  }
  const std::string crossing = error_of([&] { Track::load(write_temp("crossing.track", kCrossingOnSamples)); });
  CHECK(crossing.find("segments: ") != std::string::npos);
  CHECK(crossing.find("crosses") != std::string::npos);
}

TEST_CASE("hostile track values are refused with the field named") {
  const std::string loop =
      "segments { straight { length: 60 } } segments { arc { radius: 20 angle_deg: 180 } } "
      "segments { straight { length: 60 } } segments { arc { radius: 20 angle_deg: 180 } }";
  REQUIRE(track_error(loop) == "");
  const Case cases[] = {
      {"segments { straight { length: 10 checkpoints: 4000000000 } }", "segments[0].straight.checkpoints"},
      {"segments { straight { length: 10 checkpoints: 100000000 } }", "segments[0].straight.checkpoints"},
      {"segments { straight { length: 10000 } }", "segments[0].straight.length: 10000 is outside"},
      {"segments { arc { radius: 20 angle_deg: 1e9 } }", "segments[0].arc.angle_deg"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.value);
    CHECK(track_error(c.value).find(c.field) != std::string::npos);
  }
  CHECK(track_error(loop, "checkpoint_spacing: 1e-9").find("checkpoint_spacing: 1e-09 is outside") !=
        std::string::npos);
  CHECK(track_error(loop, "width: nan").find("width: nan") != std::string::npos);
}

TEST_CASE("a track that is not a small regular file is refused before it is read") {
  const auto load = [](const std::string& path) { return error_of([&] { Track::load(path); }); };
  CHECK(load("/dev/zero").find("/dev/zero: not a regular file") != std::string::npos);
  CHECK(load(temp_dir().string()).find(temp_dir().string() + ": is a directory, not a file") != std::string::npos);
  const auto big = temp_dir() / "big.track";
  std::filesystem::resize_file(write_temp("big.track", ""), (std::uintmax_t{16} << 20) + 1);
  CHECK(load(big.string()).find("larger than 16 MiB") != std::string::npos);
  CHECK(load((temp_dir() / "absent.track").string()).find("cannot open") != std::string::npos);
}

TEST_CASE("a race config's track is refused at load when it cannot be read") {
  const auto error = [](const std::string& track) {
    const std::string text = "track: \"" + track + "\"\n" + kKart;
    return error_of([&] { load_race_config(write_temp("bad-track.race", text)); });
  };
  CHECK(error("/dev/zero").find("track: /dev/zero: not a regular file") != std::string::npos);
  CHECK(error(temp_dir().string()).find("track: " + temp_dir().string() + ": is a directory") != std::string::npos);
  CHECK(error(kOval) == "");
}

TEST_CASE("hostile tournament spec values are refused with the field named") {
  const std::string dir_track = "tracks { track: \"" + temp_dir().string() + "\" name: \"dir\" }";
  const std::string many_teams =
      "teams { name: \"c\" controller: \"x\" } teams { name: \"d\" controller: \"x\" } "
      "teams { name: \"e\" controller: \"x\" } teams { name: \"f\" controller: \"x\" } "
      "races_per_pairing: 10000";
  CHECK(spec_error(dir_track).find("tracks[1].track: " + temp_dir().string() + ": is a directory") !=
        std::string::npos);
  CHECK(spec_error(many_teams).find("races_per_pairing: 10000 races per pairing and track make 150000 races") !=
        std::string::npos);
  const Case cases[] = {
      {"timing { control_timeout_s: inf }", "timing.control_timeout_s: inf"},
      {"tracks { track: \"/dev/zero\" name: \"zero\" }", "tracks[1].track: /dev/zero: not a regular file"},
      {"races_per_pairing: 100000000", "races_per_pairing: 1e+08 is outside [1, 10000]"},
      {"race_timeout_s: nan", "race_timeout_s: nan"},
      {"workers: 0", "workers: 0"},
      {"physics { mass: -1 }", "physics.mass"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.value);
    CHECK(spec_error(c.value).find(c.field) != std::string::npos);
  }
}

TEST_CASE("the committed configs and tracks are inside their ranges") {
  for (const auto& e : std::filesystem::directory_iterator(PITWALL_SOURCE_DIR "/tracks")) {
    if (e.path().extension() != ".track") continue;
    CAPTURE(e.path().string());
    CHECK(error_of([&] { Track::load(e.path().string()); }) == "");
  }
  for (const auto& e : std::filesystem::directory_iterator(PITWALL_SOURCE_DIR "/configs")) {
    if (e.path().extension() != ".race") continue;
    CAPTURE(e.path().string());
    CHECK(error_of([&] { load_race_config(e.path().string()); }) == "");
  }
}
