// Outside agents: karts marked external in the config are not started by
// pitwall-race, which prints the command their owners would run and waits;
// here the test is the owner and runs that very command, which starts the
// example agent of examples/c-agent (C, Cyclone's C API, protobuf-c). It
// races a 2v2 against lane followers, and as a slow reader (sleeping after
// every state) still receives every one of its events, CONTROL_REJECTED too.
// pitwall-tournament does the same for a team marked external.
#include <doctest/doctest.h>

#include <google/protobuf/util/json_util.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <thread>

#include "common/config.h"
#include "proto/tournament.pb.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

// The command pitwall-race printed for `kart`, once it is in its log.
std::string printed_command(const std::string& log, uint32_t kart) {
  const std::regex line("\\(team \\d+, c-example\\): (CYCLONEDDS_URI=.* --kart " + std::to_string(kart) + ".*)");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::smatch m;
    const std::string text = read_file(log);
    if (std::regex_search(text, m, line)) return m[1];
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return "";
}

struct Tally {
  int checkpoints = -1, laps = -1, states = -1, rejected = -1;
  uint32_t position = 0;
};

// The example's last line: "kart K: summary: states S checkpoints C laps L position P finish_time T rejected R".
Tally summary_of(const std::string& log) {
  const std::regex line(
      "summary: states (\\d+) checkpoints (\\d+) laps (\\d+) position (\\d+) finish_time \\S+ rejected (\\d+)");
  const std::string text = read_file(log);
  std::smatch m;
  Tally t;
  if (!std::regex_search(text, m, line)) return t;
  t.states = std::stoi(m[1]);
  t.checkpoints = std::stoi(m[2]);
  t.laps = std::stoi(m[3]);
  t.position = static_cast<uint32_t>(std::stoul(m[4]));
  t.rejected = std::stoi(m[5]);
  return t;
}

const proto::KartResult& result_of(const proto::Results& r, uint32_t kart) {
  for (const auto& k : r.karts())
    if (k.kart() == kart) return k;
  throw std::runtime_error("kart " + std::to_string(kart) + " not in the results");
}

// pitwall-race on `config` with its outside karts 2 and 4 started from the
// printed commands (`extra` appended to kart 4's); returns the results.
proto::Results race_with_outside_agents(const std::string& config, const std::string& out, int domain,
                                        const std::string& extra) {
  ChildProcess launcher({bin_dir() + "/pitwall-race", "--config", config, "--out", out, "--domain",
                         std::to_string(domain), "--timeout", "240"},
                        out + "/pitwall-race.log");
  std::vector<ChildProcess> agents;
  for (uint32_t kart : {2u, 4u}) {
    const std::string command = printed_command(out + "/pitwall-race.log", kart);
    REQUIRE_MESSAGE(!command.empty(), read_file(out + "/pitwall-race.log"));
    agents.emplace_back(std::vector<std::string>{"/bin/sh", "-c", command + (kart == 4 ? extra : "")},
                        out + "/c-agent-" + std::to_string(kart) + ".log");
  }
  const auto status = launcher.wait();
  INFO(read_file(out + "/pitwall-race.log"));
  CHECK(status.ok());
  for (auto& a : agents) {
    INFO(read_file(a.log_path()));
    CHECK(a.wait().ok());
  }
  return load_results_json(out + "/results.json");
}

// Everything the example counted of its own events is what the server recorded.
void check_events_match(const proto::Results& r, uint32_t kart, const std::string& log) {
  const auto& k = result_of(r, kart);
  const Tally t = summary_of(log);
  INFO(read_file(log));
  CHECK(k.controller() == "c-example");
  CHECK(k.finished());
  CHECK(t.checkpoints == static_cast<int>(k.checkpoints()));
  CHECK(t.laps == static_cast<int>(k.laps()));
  CHECK(t.position == k.position());
  CHECK(read_file(log).find("FINISH in position " + std::to_string(k.position())) != std::string::npos);
}

}  // namespace

TEST_CASE(
    "the example outside agent finishes a 2v2 race against lane followers, started from pitwall-race's "
    "printed command") {
  const auto out = out_dir("outside-2v2");
  const auto r = race_with_outside_agents(source("configs/race-2v2-complex-outside.race"), out, 131, "");
  REQUIRE(r.completed());
  REQUIRE(r.karts_size() == 4);
  for (const auto& k : r.karts()) CHECK(k.finished());
  for (uint32_t kart : {2u, 4u}) {
    CAPTURE(kart);
    check_events_match(r, kart, out + "/c-agent-" + std::to_string(kart) + ".log");
    CHECK(result_of(r, kart).late_controls() == 0);  // it answered every tick in time
    CHECK(result_of(r, kart).laps() == 3);
  }
  // The launcher started agents only for the project's karts.
  CHECK(std::filesystem::exists(out + "/logs/kart1.log"));
  CHECK_FALSE(std::filesystem::exists(out + "/logs/kart2.log"));
  CHECK_FALSE(std::filesystem::exists(out + "/logs/kart4.log"));
}

TEST_CASE("a slow reader (sleeping after every state) misses states in real time but receives every event") {
  const auto out = out_dir("outside-slow-reader");
  // The outside race on one lap of the oval, in real time.
  auto c = load_race_config(source("configs/race-2v2-complex-outside.race"));
  c.set_track(source("tracks/oval.track"));
  c.set_mode(proto::MODE_REALTIME);
  c.set_laps(1);
  // Bad controls claiming kart 4: CONTROL_REJECTED events for it. (The
  // injector's state reader must be best-effort in real time.)
  ChildProcess injector(
      {bin_dir() + "/pitwall-inject", "--domain", "132", "--kart", "4", "--rounds", "3", "--reliable-state", "false"},
      out + "/inject.log");
  const auto r = race_with_outside_agents(write_config(c, out), out, 132, " --sleep-ms 60");
  CHECK(injector.wait().ok());
  REQUIRE(r.completed());
  const std::string slow = out + "/c-agent-4.log";
  check_events_match(r, 4, slow);
  check_events_match(r, 2, out + "/c-agent-2.log");
  // 50 states a second were published; sleeping 60 ms it read at most 17 a
  // second, its team mate (not sleeping) more.
  const int published = static_cast<int>(r.race_time() * c.timing().state_hz());
  const Tally t = summary_of(slow);
  CAPTURE(published);
  CHECK(t.states > 0);
  CHECK(t.states < published / 2);
  CHECK(summary_of(out + "/c-agent-2.log").states > t.states);
  // Three rounds of a non-finite, an out-of-range and a malformed control for
  // kart 4 from the injector, which does not own kart 4: it heard of each
  // refusal (an event may stand for several), each for that reason.
  CHECK(t.rejected >= 9);
  CHECK(read_file(slow).find("CONTROL_REJECTED") != std::string::npos);
  CHECK(read_file(slow).find("which does not own it") != std::string::npos);
  CHECK(summary_of(out + "/c-agent-2.log").rejected == 0);
}

TEST_CASE("an external kart that never comes: the launcher starts no agent for it and the race does not start") {
  const auto out = out_dir("outside-absent");
  auto c = load_race_config(source("configs/race-2v2-oval.race"));
  c.mutable_karts(3)->set_external(true);
  c.mutable_karts(3)->set_controller("nobody");
  c.mutable_timing()->set_join_timeout_s(2);
  const auto r = race(write_config(c, out), out, 133);
  CHECK_FALSE(r.ok);
  CHECK(r.error.find("karts 4 did not join within 2 s") != std::string::npos);
  CHECK(std::filesystem::exists(out + "/logs/kart3.log"));
  CHECK_FALSE(std::filesystem::exists(out + "/logs/kart4.log"));
}

TEST_CASE("pitwall-tournament waits for an external team and logs the commands, and the examples race it") {
  const auto out = out_dir("outside-tournament");
  const std::string spec = out + "/spec.txtpb";
  std::ofstream(spec) << "name: \"visitors\"\n"
                         "teams { name: \"ours\" controller: \"lane-follower\" }\n"
                         "teams { name: \"visitors\" controller: \"c-example\" external: true }\n"
                         "tracks { track: \"" +
                             source("tracks/oval.track") +
                             "\" laps: 1 time_limit_s: 60 }\n"
                             "races_per_pairing: 1\nworkers: 1\ndomain_base: 134\ndomain_span: 1\n";
  const std::string log = out + "/tournament.log";
  ChildProcess tournament({bin_dir() + "/pitwall-tournament", "--spec", spec, "--out", out + "/t"}, log);
  std::vector<ChildProcess> agents;
  for (uint32_t kart : {3u, 4u}) {  // team b: karts 3 and 4
    const std::string command = printed_command(log, kart);
    REQUIRE_MESSAGE(!command.empty(), read_file(log));
    CHECK(command.find("--domain 134 --kart " + std::to_string(kart)) != std::string::npos);
    agents.emplace_back(std::vector<std::string>{"/bin/sh", "-c", command},
                        out + "/c-agent-" + std::to_string(kart) + ".log");
  }
  INFO(read_file(log));
  CHECK(tournament.wait().ok());
  for (auto& a : agents) CHECK(a.wait().ok());
  const std::string race = out + "/t/races/00000-oval-ours-vs-visitors-g0-r0";
  proto::RaceRecord rec;
  REQUIRE(google::protobuf::util::JsonStringToMessage(read_file(race + "/result.json"), &rec).ok());
  CHECK(rec.status() == "finished");
  CHECK(rec.attempts() == 1);
  for (uint32_t kart : {3u, 4u}) {
    CAPTURE(kart);
    check_events_match(rec.results(), kart, out + "/c-agent-" + std::to_string(kart) + ".log");
    CHECK_FALSE(std::filesystem::exists(race + "/logs/kart" + std::to_string(kart) + ".log"));
  }
  CHECK(std::filesystem::exists(race + "/logs/kart1.log"));
}
