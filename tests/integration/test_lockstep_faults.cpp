// Lockstep under load and faults, with real server and agent processes over
// DDS: one lap of the oval, four lane followers. The race depends only on
// its config: run with a CPU hog on every core, with an agent stopped for
// 5 s, or under a flood of 100,000 messages a second on random keys, it is
// the race run idle. A killed agent is found gone within 1 s (the server's
// log) and its kart is slowed to a standstill while the others race on.
#include <doctest/doctest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "common/config.h"
#include "common/replay.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

using clock_type = std::chrono::steady_clock;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The race every test runs: the lane followers on the oval, lockstep, `laps`
// laps (about 0.13 s of wall time each on an idle machine), 60 s of race time
// a lap.
std::string short_race(const std::string& dir, int laps = 1) {
  auto c = load_race_config(source("configs/race-2v2-oval.race"));
  c.set_track(source("tracks/oval.track"));
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(60.0 * laps);
  return write_config(c, dir);
}

std::string made(const std::string& dir) {
  std::filesystem::create_directories(dir);
  return dir;
}

// A server and its four agents as separate processes (the test holds their pids).
struct Race {
  std::string out;
  ChildProcess server;
  std::vector<ChildProcess> agents;

  Race(const std::string& config, const std::string& out_dir, int domain)
      : out(made(out_dir)),
        server(
            {bin_dir() + "/pitwall-server", "--config", config, "--out", out_dir, "--domain", std::to_string(domain)},
            out_dir + "/server.log") {
    for (int kart = 1; kart <= 4; ++kart)
      agents.emplace_back(std::vector<std::string>{bin_dir() + "/pitwall-agent", "--config", config, "--kart",
                                                   std::to_string(kart), "--domain", std::to_string(domain)},
                          out_dir + "/kart" + std::to_string(kart) + ".log");
  }

  // Until the server says the race started (true), or 60 s.
  bool wait_started() const {
    const auto deadline = clock_type::now() + std::chrono::seconds(60);
    while (clock_type::now() < deadline) {
      if (read_file(out + "/server.log").find("race starts") != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  proto::Results finish() {
    const auto st = server.wait();
    INFO(read_file(out + "/server.log"));
    CHECK(st.ok());
    for (auto& a : agents) a.wait();
    return load_results_json(out + "/results.json");
  }
};

proto::Results run_plain(const std::string& config, const std::string& out, int domain) {
  Race r(config, out, domain);
  return r.finish();
}

void check_clean(const proto::Results& r) {
  CHECK(r.completed());
  for (const auto& k : r.karts()) {
    CAPTURE(k.kart());
    CHECK(k.late_controls() == 0);
    CHECK(k.agent_lost() == 0);
  }
}

// Milliseconds since midnight, local time (the server log's clock).
int64_t local_ms_of_day(std::chrono::system_clock::time_point t) {
  const std::time_t secs = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  localtime_r(&secs, &tm);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count() % 1000;
  return ((tm.tm_hour * 60 + tm.tm_min) * 60 + tm.tm_sec) * 1000LL + ms;
}

// The "[HH:MM:SS.mmm]" of the first server log line containing `text`, or -1.
int64_t logged_at(const std::string& log, const std::string& text) {
  const std::regex line("\\[(\\d\\d):(\\d\\d):(\\d\\d)\\.(\\d\\d\\d)\\] [^\\n]*" + text);
  std::smatch m;
  if (!std::regex_search(log, m, line)) return -1;
  return ((std::stoll(m[1]) * 60 + std::stoll(m[2])) * 60 + std::stoll(m[3])) * 1000 + std::stoll(m[4]);
}

}  // namespace

TEST_CASE("lockstep: the race run idle and with a CPU hog on every core gives byte-identical replays") {
  const auto dir = out_dir("lockstep-hog");
  const auto config = short_race(dir);
  const auto idle = run_plain(config, dir + "/idle", 141);
  check_clean(idle);
  std::vector<ChildProcess> hogs;
  const long cores = sysconf(_SC_NPROCESSORS_ONLN);
  for (long i = 0; i < cores; ++i)
    hogs.emplace_back(std::vector<std::string>{"/bin/sh", "-c", "while :; do :; done"}, dir + "/hog.log");
  const auto loaded = run_plain(config, dir + "/loaded", 141);
  for (auto& h : hogs) h.terminate();
  check_clean(loaded);
  MESSAGE("idle " << idle.wall_time() << " s, with " << cores << " hogs " << loaded.wall_time() << " s");
  CHECK(slurp(dir + "/idle/race.replay") == slurp(dir + "/loaded/race.replay"));
}

TEST_CASE("lockstep: an agent stopped for 5 s and continued leaves the race identical") {
  const auto dir = out_dir("lockstep-sigstop");
  const auto config = short_race(dir);
  const auto reference = run_plain(config, dir + "/ref", 142);
  check_clean(reference);
  Race race(config, dir + "/stopped", 142);
  REQUIRE(race.wait_started());
  race.agents[1].signal(SIGSTOP);  // kart 2
  std::this_thread::sleep_for(std::chrono::seconds(5));
  race.agents[1].signal(SIGCONT);
  const auto r = race.finish();
  check_clean(r);
  CHECK(r.wall_time() > 5.0);  // the server waited for it
  CHECK(slurp(dir + "/ref/race.replay") == slurp(dir + "/stopped/race.replay"));
}

TEST_CASE("lockstep: a killed agent is found gone within 1 s and its kart slowed to a standstill") {
  const auto dir = out_dir("lockstep-kill");
  // 10 laps: the kill 100 ms after the start lands mid-race (1 lap can be
  // over by then, and kart 2 finished before its agent was killed).
  const auto config = short_race(dir, 10);
  Race race(config, dir, 143);
  REQUIRE(race.wait_started());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto killed_at = std::chrono::system_clock::now();
  race.agents[1].signal(SIGKILL);  // kart 2
  const auto r = race.finish();
  const std::string log = read_file(dir + "/server.log");
  const int64_t found = logged_at(log, "kart 2: its agent is gone");
  REQUIRE(found >= 0);
  const int64_t latency = (found - local_ms_of_day(killed_at) + 86400000) % 86400000;
  MESSAGE("kart 2's agent found gone " << latency << " ms after the kill");
  CHECK(latency < 1000);
  REQUIRE(r.completed());
  for (const auto& k : r.karts()) {
    CAPTURE(k.kart());
    CHECK(k.late_controls() == 0);  // nobody waited for the guard
    CHECK(k.agent_lost() == (k.kart() == 2 ? 1u : 0u));
    if (k.kart() == 2) CHECK_FALSE(k.finished());
  }
  // From the last control its agent sent, kart 2 only gets slow-downs and
  // comes to a standstill.
  ReplayReader reader(dir + "/race.replay");
  proto::ReplayRecord rec;
  double last_speed = -1, last_steer = 1;
  int slowed = 0;
  while (reader.next(rec)) {
    if (rec.has_control() && rec.control().kart() == 2) {
      slowed = rec.control().throttle() <= 0.0 ? slowed + 1 : 0;
      last_steer = rec.control().steer();
    }
    if (rec.has_state())
      for (const auto& k : rec.state().karts())
        if (k.kart() == 2) last_speed = k.speed();
  }
  CHECK(slowed > 0);
  CHECK(last_steer == 0.0);
  CHECK(last_speed >= 0.0);
  CHECK(last_speed < 0.3);
}

TEST_CASE("lockstep: a flood of 100,000 messages a second on random keys leaves the race identical") {
  const auto dir = out_dir("lockstep-flood");
  const auto config = short_race(dir);
  const auto reference = run_plain(config, dir + "/ref", 144);
  check_clean(reference);
  Race race(config, dir + "/flood", 144);
  ChildProcess injector(
      {bin_dir() + "/pitwall-inject", "--domain", "144", "--flood", "100000", "--flood-seconds", "60"},
      dir + "/inject.log");
  const auto r = race.finish();
  CHECK(injector.wait().ok());
  INFO(read_file(dir + "/inject.log"));
  check_clean(r);
  const auto& rej = r.rejected();
  MESSAGE("refused during the race: " << rej.unknown_kart() << " controls, " << rej.unknown_kart_plan() << " plans, "
                                      << rej.late_announce() << " announces; wall time " << r.wall_time() << " s");
  CHECK(rej.unknown_kart() > 1000);
  CHECK(rej.unknown_kart_plan() > 1000);
  CHECK(rej.late_announce() > 1000);
  CHECK(records_without_rejections(dir + "/ref/race.replay") == records_without_rejections(dir + "/flood/race.replay"));
}
