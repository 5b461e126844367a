// Race configs: a broken file gets a clear error naming the field; defaults.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "common/config.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto dir = test::scratch_dir("pitwall-test-config");
  const auto path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& text) {
  try {
    load_race_config(write_temp("bad.race", text));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kKart = "karts { id: 1 team: 1 controller: \"lane-follower\" }\n";

}  // namespace

TEST_CASE("the shipped configs load, with the paper's defaults") {
  for (const char* name : {"race-2v2-complex", "race-2v2-oval", "race-3teams-oval", "race-2v2-complex-realtime",
                           "race-2v2-complex-outside"}) {
    CAPTURE(name);
    const auto c = load_race_config(std::string(PITWALL_SOURCE_DIR) + "/configs/" + name + ".race");
    CHECK(std::filesystem::path(c.track()).is_absolute());
    CHECK(std::filesystem::exists(c.track()));
    CHECK(c.timing().physics_hz() == 100.0);
    CHECK(c.timing().state_hz() == 50.0);
    CHECK(ticks_per_state(c) == 2);
    CHECK(c.physics().top_speed() == 15.0);
    CHECK(c.physics().max_accel() == 7.0);
    CHECK(c.physics().max_brake() == 16.0);
    CHECK(c.physics().initial_wear() == 0.25);
  }
}

TEST_CASE("a broken config file names the problem") {
  CHECK(error_of("track: \"t\"\nlaps: three\n").find("bad.race:2:") != std::string::npos);  // syntax, with the line
  CHECK(error_of(kKart).find("missing required field(s): track") != std::string::npos);
  CHECK(error_of(std::string("track: \"t\" laps: 0\n") + kKart).find("laps: 0 is outside [1, 1000]") !=
        std::string::npos);
  CHECK(error_of("track: \"t\"\n").find("karts: at least one kart") != std::string::npos);
  CHECK(error_of(std::string("track: \"t\"\n") + kKart + kKart).find("karts[1].id: 1 is used twice") !=
        std::string::npos);
  CHECK(error_of(std::string("track: \"t\" timing { physics_hz: 100 state_hz: 30 }\n") + kKart)
            .find("timing.state_hz: must divide physics_hz") != std::string::npos);
  CHECK(error_of(std::string("track: \"t\" transport { domain: 300 }\n") + kKart).find("transport.domain") !=
        std::string::npos);
  CHECK(error_of(std::string("track: \"t\" rules { s0: 0.5 s1: 0.1 }\n") + kKart).find("s0 <= s1") !=
        std::string::npos);
  CHECK(error_of(std::string("track: \"t\"\nkarts { id: 1 team: 1 controller: \"x\" grid_slot: 4 }\n"))
            .find("karts[0].grid_slot") != std::string::npos);
  CHECK(error_of(std::string("track: \"t\" colour: 3\n") + kKart).find("colour") !=
        std::string::npos);  // unknown field
}

TEST_CASE("external karts: marked, or driven by a human, and they need no registered controller") {
  proto::KartConfig k;
  k.set_id(1);
  k.set_team(1);
  k.set_controller("lane-follower");
  CHECK_FALSE(is_external(k));
  k.set_external(true);
  CHECK(is_external(k));
  k.set_external(false);
  k.set_controller(kHumanController);
  CHECK(is_external(k));

  const auto c = load_race_config(
      write_temp("external.race", std::string("track: \"" PITWALL_SOURCE_DIR "/tracks/oval.track\"\n") + kKart +
                                      "karts { id: 2 team: 2 controller: \"my own C agent\" "
                                      "external: true }\n"
                                      "karts { id: 3 team: 2 controller: \"human\" }\n"));
  const std::vector<std::string> registered{"lane-follower", "mcts-lqng"};
  CHECK_NOTHROW(check_controllers(c, registered));
  auto typo = c;
  typo.mutable_karts(0)->set_controller("lane-folower");
  try {
    check_controllers(typo, registered);
    FAIL("a misspelt controller passed");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    CHECK(what.find("karts[0].controller") != std::string::npos);
    CHECK(what.find("lane-folower") != std::string::npos);
    CHECK(what.find("known: lane-follower, mcts-lqng") != std::string::npos);
  }
  auto unmarked = c;
  unmarked.mutable_karts(1)->set_external(false);
  CHECK_THROWS_AS(check_controllers(unmarked, registered), ConfigError);
}
