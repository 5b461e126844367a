// The launchers and external karts: which karts they wait for, and the
// command an owner would run (printed by pitwall-race, logged by
// pitwall-tournament). Races with external karts: tests/integration/test_outside_agent.cpp.
#include <doctest/doctest.h>

#include <cstdlib>

#include "common/config.h"
#include "common/dds.h"
#include "common/textproto.h"
#include "tools/lib/launch.h"

using namespace pitwall;

namespace {

proto::RaceConfig two_external() {
  proto::RaceConfig c;
  parse_text(R"(
    track: "t.track"
    mode: MODE_LOCKSTEP
    timing { join_timeout_s: 45 }
    karts { id: 1 team: 1 controller: "lane-follower" name: "blue-1" }
    karts { id: 2 team: 2 controller: "c-example" name: "red-1" external: true }
    karts { id: 3 team: 1 controller: "human" name: "you" }
  )",
             "test config", c);
  return c;
}

}  // namespace

TEST_CASE("no external kart: no notice") {
  auto c = two_external();
  c.mutable_karts()->DeleteSubrange(1, 2);
  CHECK(external_karts_notice(c, 131, "/b").empty());
}

TEST_CASE("the notice names each external kart and the command for it, with the race's Cyclone XML") {
  ::unsetenv("CYCLONEDDS_URI");
  auto c = two_external();
  const std::string n = external_karts_notice(c, 131, "/b");
  CHECK(n.find("waiting for 2 external karts on DDS domain 131 (the server gives up after 45 s)") == 0);
  CHECK(n.find("kart 1") == std::string::npos);  // started by the launcher
  CHECK(n.find("kart 2 \"red-1\" (team 2, c-example): CYCLONEDDS_URI='" + dds::loopback_config() +
               "' /b/pitwall-c-agent --domain 131 --kart 2\n") != std::string::npos);
  CHECK(n.find("kart 3 \"you\" (team 1, human): driven from pitwall-view's page") != std::string::npos);

  // Real time: the agent must read states best-effort. A network XML of the
  // config is quoted for the shell.
  c.set_mode(proto::MODE_REALTIME);
  c.mutable_transport()->set_cyclone_config("<CycloneDDS><Domain id='any'/></CycloneDDS>");
  const std::string r = external_karts_notice(c, 7, "/b");
  CHECK(r.find("CYCLONEDDS_URI='<CycloneDDS><Domain id='\\''any'\\''/></CycloneDDS>' /b/pitwall-c-agent --domain 7 "
               "--kart 2 --realtime") != std::string::npos);
}

TEST_CASE("with $CYCLONEDDS_URI set and no XML in the config, the owner's shell brings its own") {
  ::setenv("CYCLONEDDS_URI", "file:///etc/cyclone.xml", 1);
  const std::string n = external_karts_notice(two_external(), 131, "/b");
  ::unsetenv("CYCLONEDDS_URI");
  CHECK(n.find("(team 2, c-example): /b/pitwall-c-agent --domain 131 --kart 2") != std::string::npos);
}

TEST_CASE("the README shows the loopback configuration that loopback_config() builds") {
  const std::string readme = read_file(std::string(PITWALL_SOURCE_DIR) + "/README.md");
  const auto marker = readme.find("<!-- loopback_config()");
  REQUIRE(marker != std::string::npos);
  const auto begin = readme.find("```xml\n", marker);
  REQUIRE(begin != std::string::npos);
  const auto end = readme.find("\n```", begin + 7);
  CHECK(readme.substr(begin + 7, end - begin - 7) == dds::loopback_config());
}

TEST_CASE("the results line counts every kind of rejected message, each by its name") {
  proto::Results r;
  CHECK(format_results(r).find("rejected messages: 0\n") != std::string::npos);
  r.mutable_rejected()->set_non_finite(2);
  r.mutable_rejected()->set_stale(3);
  r.mutable_rejected()->set_malformed_plan(1);
  const std::string text = format_results(r);
  CHECK(text.find("rejected messages: 6 (non_finite 2, stale 3, malformed_plan 1)") != std::string::npos);
}
