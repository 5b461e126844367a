// An open race (no keystore) against an intruder written to the documented
// interface (tools/pitwall-inject --attack, docs/security.md): real server
// and agent processes over DDS. The intruder joins a running lockstep 2v2
// race and answers every state of the server with announces of every kart,
// a control and a plan for another team's kart, a forged state (the final
// phase, a huge tick, NaN speeds, huge lanes, NaN arc lengths) and forged
// results. Nothing it sends is applied or recorded: no agent crashes, every
// kart finishes, and the replay is the undisturbed race's but for the
// refusal counters of its results record. Announcing every kart before the
// agents start does not start the race.
#include <doctest/doctest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "common/config.h"
#include "common/dds.h"
#include "common/replay.h"
#include "proto/event.pb.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

constexpr int kDomain = 146;

// One lap of the oval, lockstep: team 1 MCTS pursuit planners (plans, the
// racing game, lanes from the state), team 2 lane followers (arc lengths).
std::string race_config(const std::string& dir) {
  auto c = load_race_config(source("configs/race-2v2-mcts.race"));
  c.set_track(source("tracks/oval.track"));
  c.set_laps(1);
  c.set_time_limit_s(90);
  c.mutable_timing()->set_control_timeout_s(120);  // a loaded machine never reaches the guard
  for (auto& k : *c.mutable_karts())
    if (k.controller() == "mcts-pursuit") (*k.mutable_params())["iterations"] = "300";
  return write_config(c, dir);
}

uint64_t plans_in(const std::string& path) {
  ReplayReader reader(path);
  proto::ReplayRecord rec;
  uint64_t n = 0;
  while (reader.next(rec)) {
    CHECK((!rec.has_plan() || rec.plan().planner() != "intruder"));
    n += rec.has_plan();
  }
  return n;
}

// "refused N states: untrusted U, ..." of an agent's last line.
uint64_t untrusted_states(const std::string& log) {
  const std::regex re("refused (\\d+) states: untrusted (\\d+)");
  std::smatch m;
  return std::regex_search(log, m, re) ? std::stoull(m[2]) : 0;
}

void check_all_finished(const proto::Results& r) {
  CHECK(r.completed());
  CHECK(r.race() != "forged");
  for (const auto& k : r.karts()) {
    CAPTURE(k.kart());
    CHECK(k.finished());
    CHECK(k.controller() != "intruder");
    CHECK(k.late_controls() == 0);
  }
}

}  // namespace

TEST_CASE("open race: an intruder's controls, plans, announces, states and results change nothing") {
  const auto dir = out_dir("intruder");
  const auto config = race_config(dir);
  const auto calm = race(config, dir + "/calm", kDomain);
  INFO(calm.error);
  REQUIRE(calm.ok);
  check_all_finished(calm.results);

  dds::Participant watcher(kDomain, "");
  dds::Reader events(watcher, dds::Topic::Events);  // keeps every event until taken
  ChildProcess intruder({bin_dir() + "/pitwall-inject", "--domain", std::to_string(kDomain), "--attack", "--kart", "1",
                         "--attack-seconds", "200"},
                        dir + "/intruder.log");
  const auto attacked = race(config, dir + "/attacked", kDomain);
  const auto st = intruder.wait();
  const std::string intruder_log = read_file(dir + "/intruder.log");
  INFO(attacked.error);
  INFO(intruder_log);
  REQUIRE(st.ok());
  REQUIRE(attacked.ok);  // the launcher: every agent exited 0 (none crashed)
  check_all_finished(attacked.results);

  // It attacked the whole race: a control and a plan for kart 1, announces
  // and a forged state on every state of the server.
  const std::regex sent("attack: (\\d+) states");
  std::smatch m;
  REQUIRE(std::regex_search(intruder_log, m, sent));
  const uint64_t states = std::stoull(m[1]);
  MESSAGE("the intruder answered " << states << " states of the server");
  CHECK(states > 100);

  // The server refused each kind under its own reason.
  const auto& rej = attacked.results.rejected();
  MESSAGE("refused: not_owner " << rej.not_owner() << ", not_owner_plan " << rej.not_owner_plan() << ", claim_taken "
                                << rej.claim_taken());
  CHECK(rej.not_owner() > states / 2);
  CHECK(rej.not_owner_plan() > states / 2);
  CHECK(rej.claim_taken() > states);  // four karts a state
  CHECK(rej.stale() + rej.malformed() + rej.non_finite() + rej.out_of_range() == 0);
  const std::string server_log = read_file(dir + "/attacked/logs/server.log");
  CHECK(server_log.find("which does not own it") != std::string::npos);
  CHECK(server_log.find("refused: participant") != std::string::npos);
  // ... and told the events topic: refused claims, kart 1's refused controls.
  uint64_t claims = 0, kart1_refused = 0;
  events.take([&](const dds::Sample& s) {
    proto::Event e;
    if (!s.parse(e)) return;
    if (e.kind() == proto::Event::CLAIM_REFUSED && e.detail().find("refused: participant") != std::string::npos)
      ++claims;
    if (e.kind() == proto::Event::CONTROL_REJECTED && e.kart() == 1 &&
        e.detail().find("which does not own it") != std::string::npos)
      kart1_refused += e.count();
  });
  MESSAGE("events: " << claims << " CLAIM_REFUSED, CONTROL_REJECTED for kart 1 standing for " << kart1_refused);
  CHECK(claims > 0);
  CHECK(kart1_refused == rej.not_owner());

  // Every agent refused the forged states (they come from another writer)
  // and the forged results.
  for (int kart = 1; kart <= 4; ++kart) {
    CAPTURE(kart);
    const std::string log = read_file(dir + "/attacked/logs/kart" + std::to_string(kart) + ".log");
    INFO(tail_file(dir + "/attacked/logs/kart" + std::to_string(kart) + ".log", 3));
    CHECK(untrusted_states(log) > states / 2);
  }

  // Nothing it sent was applied or recorded: the replay is the calm race's,
  // its plans the planners' own, but for the refusal counters.
  CHECK(plans_in(dir + "/attacked/race.replay") == plans_in(dir + "/calm/race.replay"));
  CHECK(plans_in(dir + "/calm/race.replay") > 0);
  CHECK(records_without_rejections(dir + "/calm/race.replay") ==
        records_without_rejections(dir + "/attacked/race.replay"));
}

TEST_CASE("open race: every kart announced before the agents start does not start the race") {
  const auto dir = out_dir("squatter");
  auto c = load_race_config(source("configs/race-2v2-oval.race"));
  c.set_track(source("tracks/oval.track"));
  c.set_laps(1);
  c.mutable_timing()->set_join_timeout_s(20);
  const auto config = write_config(c, dir);
  const std::string domain = std::to_string(kDomain + 1);
  ChildProcess server({bin_dir() + "/pitwall-server", "--config", config, "--out", dir, "--domain", domain},
                      dir + "/server.log");
  ChildProcess squatter(
      {bin_dir() + "/pitwall-inject", "--domain", domain, "--squat", "1,2,3,4", "--attack-seconds", "30"},
      dir + "/squatter.log");
  // The squatter holds a kart before any agent runs.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  while (read_file(dir + "/server.log").find("joined: squatter") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(read_file(dir + "/server.log").find("joined: squatter") != std::string::npos);
  std::vector<ChildProcess> agents;
  for (const auto& k : c.karts())
    agents.emplace_back(std::vector<std::string>{bin_dir() + "/pitwall-agent", "--config", config, "--kart",
                                                 std::to_string(k.id()), "--domain", domain},
                        dir + "/kart" + std::to_string(k.id()) + ".log");
  const auto st = server.wait();
  squatter.terminate();
  for (auto& a : agents) {
    // No agent crashes: it is told the race is over (0), or, when the
    // server gave up before it answered its announce, it gives up (3).
    const auto as = a.wait();
    CAPTURE(as.describe());
    CHECK(as.signal == 0);
    CHECK((as.code == 0 || as.code == 3));
  }
  INFO(read_file(dir + "/server.log"));
  CHECK_FALSE(st.ok());
  const auto r = load_results_json(dir + "/results.json");
  CHECK_FALSE(r.completed());
  MESSAGE("the server: " << r.error());
  CHECK(r.error().find("race never started") != std::string::npos);
  // The squatter owns one kart (the others would be a second kart for it),
  // that kart's agent finds it taken: the race cannot tell which claimant
  // is that kart's agent.
  CHECK(r.error().find("claimed by participant") != std::string::npos);
  CHECK(r.rejected().claim_second_kart() >= 3);
  CHECK(r.rejected().claim_taken() >= 1);
}
