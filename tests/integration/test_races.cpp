// Whole races as real processes over Cyclone DDS on loopback: one server and
// one agent process per kart, started by the launcher.
#include <doctest/doctest.h>

#include <csignal>
#include <filesystem>
#include <thread>

#include <unistd.h>

#include "common/replay.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

void check_classified(const proto::Results& r, int karts) {
  REQUIRE(r.completed());
  REQUIRE(r.karts_size() == karts);
  for (int i = 0; i < karts; ++i) {
    CAPTURE(i);
    CHECK(r.karts(i).finished());
    CHECK(r.karts(i).position() == static_cast<uint32_t>(i + 1));
    if (i > 0) CHECK(r.karts(i).finish_time() >= r.karts(i - 1).finish_time());
  }
}

}  // namespace

TEST_CASE("a 2v2 race on the complex track finishes with four classified karts") {
  const auto out = out_dir("race-2v2");
  const auto r = race(source("configs/race-2v2-complex.race"), out, 101);
  INFO(r.error);
  REQUIRE(r.ok);
  check_classified(r.results, 4);
  // Team points: the four finishing positions share 10 + 7.5 + 6 + 4.
  REQUIRE(r.results.teams_size() == 2);
  CHECK(r.results.teams(0).points() + r.results.teams(1).points() == doctest::Approx(27.5));
  CHECK(r.results.teams(0).points() >= r.results.teams(1).points());
  // Nothing was late or rejected in a clean lockstep race.
  for (const auto& k : r.results.karts()) CHECK(k.late_controls() == 0);
  CHECK(r.results.rejected().malformed() == 0);
  CHECK(std::filesystem::file_size(out + "/race.svg") > 10000);
  CHECK(std::filesystem::exists(out + "/results.json"));
}

TEST_CASE("a three-team race of six karts finishes") {
  const auto r = race(source("configs/race-3teams-oval.race"), out_dir("race-3teams"), 102);
  INFO(r.error);
  REQUIRE(r.ok);
  check_classified(r.results, 6);
  CHECK(r.results.teams_size() == 3);
}

TEST_CASE("lockstep: two runs of one config and seed give byte-identical replays") {
  const auto a = out_dir("determinism-a"), b = out_dir("determinism-b");
  const auto ra = race(source("configs/race-2v2-oval.race"), a, 103);
  const auto rb = race(source("configs/race-2v2-oval.race"), b, 103);  // the domain is in the replay's config
  INFO(ra.error << rb.error);
  REQUIRE(ra.ok);
  REQUIRE(rb.ok);
  const std::string x = read_file(a + "/race.replay"), y = read_file(b + "/race.replay");
  CHECK(x.size() > 100000);
  CHECK(x.size() == y.size());
  const bool identical = x == y;
  CHECK(identical);
  // And the replay is the race: it ends with the results record.
  ReplayReader reader(a + "/race.replay");
  proto::ReplayRecord rec, last;
  int states = 0;
  while (reader.next(rec)) {
    states += rec.has_state();
    last = rec;
  }
  CHECK_FALSE(reader.truncated());
  REQUIRE(last.has_results());
  CHECK(static_cast<uint64_t>(states) == last.results().ticks());
}

TEST_CASE("bad input is counted as rejected while the race finishes") {
  const auto out = out_dir("bad-input");
  // The injector joins the race's domain and sends NaN, garbage, unknown-kart
  // and out-of-range controls once the race runs.
  ChildProcess injector({bin_dir() + "/pitwall-inject", "--domain", "105", "--kart", "1", "--rounds", "5"},
                        out + "/inject.log");
  const auto r = race(source("configs/race-2v2-oval.race"), out, 105);
  const auto st = injector.wait();
  INFO(r.error);
  INFO(tail_file(out + "/inject.log", 10));
  REQUIRE(st.ok());
  REQUIRE(r.ok);
  check_classified(r.results, 4);
  // The injector's participant does not own kart 1: its NaN, garbage and
  // out-of-range controls for kart 1 are refused for that, before they are
  // parsed (the checks of the values: tests/unit/test_control_desk.cpp).
  const auto& rej = r.results.rejected();
  CHECK(rej.not_owner() == 15);
  CHECK(rej.non_finite() + rej.malformed() + rej.out_of_range() == 0);
  CHECK(rej.unknown_kart() == 5);
}

TEST_CASE("a real-time race finishes, paced by the wall clock, its processes under SCHED_FIFO") {
  const auto out = out_dir("realtime");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.set_mode(proto::MODE_REALTIME);
  config.set_laps(1);
  config.mutable_timing()->set_realtime_priority(10);
  const auto r = race(write_config(config, out), out, 106);
  INFO(r.error);
  REQUIRE(r.ok);
  check_classified(r.results, 4);
  // Real time: the wall clock took at least the race time.
  CHECK(r.results.wall_time() >= r.results.race_time() * 0.98);
  CHECK(r.results.control_latency().samples() > 1000);
  // As root (CI) the server and every agent ran real-time; otherwise each
  // said why not and raced at normal priority.
  const std::string expect = geteuid() == 0 ? "running real-time (SCHED_FIFO 10)" : "could not run real-time";
  for (const std::string log : {"server", "kart1", "kart2", "kart3", "kart4"}) {
    CAPTURE(log);
    CHECK(read_file(out + "/logs/" + log + ".log").find(expect) != std::string::npos);
  }
}

TEST_CASE("the launcher fails when an agent crashes, and when the race never starts") {
  SUBCASE("an agent that cannot start") {
    const auto out = out_dir("crash");
    auto config = load_race_config(source("configs/race-2v2-oval.race"));
    config.mutable_karts(2)->set_controller("no-such-controller");
    config.mutable_timing()->set_join_timeout_s(5);
    const auto r = race(write_config(config, out), out, 107);
    CHECK_FALSE(r.ok);
    CHECK(r.error.find("agent of kart 3 failed") != std::string::npos);
    CHECK(r.error.find("unknown controller 'no-such-controller'") != std::string::npos);
  }
  SUBCASE("a kart that never joins") {
    const auto out = out_dir("never-started");
    auto config = load_race_config(source("configs/race-2v2-oval.race"));
    config.mutable_timing()->set_join_timeout_s(2);
    const std::string path = write_config(config, out);
    ChildProcess server({bin_dir() + "/pitwall-server", "--config", path, "--out", out, "--domain", "108"},
                        out + "/server.log");
    const auto st = server.wait();
    CHECK(st.code == 3);
    const auto results = load_results_json(out + "/results.json");
    CHECK_FALSE(results.completed());
    CHECK(results.error().find("never started") != std::string::npos);
  }
}

TEST_CASE("pitwall-render draws a replay") {
  const auto out = out_dir("render");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.set_laps(1);
  const auto r = race(write_config(config, out), out, 109);
  REQUIRE(r.ok);
  ChildProcess render({bin_dir() + "/pitwall-render", "--replay", out + "/race.replay", "--out", out + "/again.svg"},
                      out + "/render.log");
  REQUIRE(render.wait().ok());
  const std::string svg = read_file(out + "/again.svg");
  CHECK(svg.rfind("<svg", 0) == 0);
  // Walls + lanes + one trajectory per kart.
  size_t paths = 0;
  for (size_t p = svg.find("<path"); p != std::string::npos; p = svg.find("<path", p + 1)) ++paths;
  CHECK(paths >= 1 + 4 + 4);
  CHECK(svg.find("P1") != std::string::npos);
}

TEST_CASE("real time: a kart whose agent dies slows to a stop and the race goes on") {
  const auto out = out_dir("agent-dies");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.set_mode(proto::MODE_REALTIME);
  config.set_laps(1);
  config.set_time_limit_s(30);
  const std::string path = write_config(config, out);
  const std::string domain = "110";
  ChildProcess server({bin_dir() + "/pitwall-server", "--config", path, "--out", out, "--domain", domain},
                      out + "/server.log");
  std::vector<ChildProcess> agents;
  for (int k = 1; k <= 4; ++k)
    agents.emplace_back(std::vector<std::string>{bin_dir() + "/pitwall-agent", "--config", path, "--kart",
                                                 std::to_string(k), "--domain", domain},
                        out + "/kart" + std::to_string(k) + ".log");
  std::this_thread::sleep_for(std::chrono::seconds(4));
  REQUIRE_FALSE(agents[3].poll().has_value());
  agents[3].terminate();  // kart 4's agent goes away mid-race
  const auto st = server.wait();
  INFO(tail_file(out + "/server.log", 20));
  REQUIRE(st.ok());
  const auto r = load_results_json(out + "/results.json");
  REQUIRE(r.completed());
  int finished = 0;
  for (const auto& k : r.karts()) {
    if (k.kart() == 4) {
      CHECK_FALSE(k.finished());
      CHECK(k.late_controls() >= 1);
    } else {
      finished += k.finished();
    }
  }
  CHECK(finished == 3);
  // The replay shows kart 4 standing still at the end, not crashing on.
  ReplayReader reader(out + "/race.replay");
  proto::ReplayRecord rec;
  proto::KartState last4;
  while (reader.next(rec))
    if (rec.has_state())
      for (const auto& k : rec.state().karts())
        if (k.kart() == 4) last4 = k;
  CHECK(std::abs(last4.speed()) < 0.5);
  for (auto& a : agents) a.wait();
}

TEST_CASE("a server killed mid-race leaves a replay that loses at most the last second") {
  const auto out = out_dir("server-killed");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.set_mode(proto::MODE_REALTIME);
  config.set_laps(2);
  const std::string path = write_config(config, out);
  const std::string domain = "111";
  ChildProcess server({bin_dir() + "/pitwall-server", "--config", path, "--out", out, "--domain", domain},
                      out + "/server.log");
  std::vector<ChildProcess> agents;
  for (int k = 1; k <= 4; ++k)
    agents.emplace_back(std::vector<std::string>{bin_dir() + "/pitwall-agent", "--config", path, "--kart",
                                                 std::to_string(k), "--domain", domain, "--server-timeout", "2"},
                        out + "/kart" + std::to_string(k) + ".log");
  // Wait for the start, race for 5 s, then kill the server without warning.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (read_file(out + "/server.log").find("race starts") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::seconds(5));
  server.signal(SIGKILL);
  REQUIRE(server.wait().signal == SIGKILL);
  ReplayReader reader(out + "/race.replay");
  proto::ReplayRecord rec;
  double last = 0;
  bool header = false;
  while (reader.next(rec)) {
    header |= rec.has_header();
    if (rec.has_state()) last = rec.state().time();
  }
  CHECK(header);
  // 5 s of racing happened; at most the last second of it is lost.
  CHECK(last >= 5.0 - 1.0 - 0.2);
  CHECK(last <= 5.5);
  // And readers are told: no trailer, the replay was cut short.
  CHECK(reader.truncated());
  // The agents notice the server is gone and leave with their error code.
  for (auto& a : agents) CHECK(a.wait().code == 3);
}

TEST_CASE("lockstep with planners: a hierarchical race replays byte for byte, plans included") {
  const auto a = out_dir("determinism-mcts-a"), b = out_dir("determinism-mcts-b");
  auto config = load_race_config(source("configs/race-2v2-mcts.race"));
  config.set_laps(1);
  config.set_track(source("tracks/oval.track"));
  for (auto& k : *config.mutable_karts())
    if (k.controller() == "mcts-pursuit") (*k.mutable_params())["iterations"] = "3000";
  const auto ra = race(write_config(config, a), a, 112);
  const auto rb = race(write_config(config, a), b, 112);
  INFO(ra.error << rb.error);
  REQUIRE(ra.ok);
  REQUIRE(rb.ok);
  const std::string x = read_file(a + "/race.replay"), y = read_file(b + "/race.replay");
  const bool identical = x == y;
  CHECK(identical);
  ReplayReader reader(a + "/race.replay");
  proto::ReplayRecord rec;
  int plans = 0;
  while (reader.next(rec)) plans += rec.has_plan() && rec.plan().waypoints_size() > 0;
  // Two planning karts, 2 Hz, about 20 s of racing: dozens of plans.
  CHECK(plans > 40);
}
