// Tournaments as real processes: pitwall-tournament runs every race as a
// server + agent processes over DDS. Locally in parallel and on a one-node
// Slurm cluster (tools/slurm/start-cluster.sh) the tables are identical for
// identical seeds (lockstep); a runner killed mid-way resumes and every race
// is recorded exactly once; a race that cannot run is retried once, then
// recorded as failed with its logs kept.
#include <doctest/doctest.h>
#include <google/protobuf/util/json_util.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "common/textproto.h"
#include "race_harness.h"
#include "tools/lib/process.h"
#include "tools/lib/stop_signals.h"
#include "tools/tournament/report.h"
#include "tools/tournament/runner.h"
#include "tools/tournament/slurm.h"

using namespace pitwall;
using namespace pitwall::testing;
namespace fs = std::filesystem;

namespace {

// Two lane-follower parameter sets as two "controllers", one lap of the oval.
std::string small_spec(const std::string& dir, int races, int workers, const std::string& extra = "") {
  const std::string text = R"(
name: "small"
teams { name: "cautious" controller: "lane-follower" params { key: "max_speed" value: "10" } params { key: "grip_margin" value: "0.7" } }
teams { name: "aggressive" controller: "lane-follower" params { key: "grip_margin" value: "0.95" } params { key: "follow_gap" value: "3" } }
tracks { track: ")" + source("tracks/oval.track") +
                           R"(" laps: 1 time_limit_s: 60 }
races_per_pairing: )" + std::to_string(races) +
                           R"(
base_seed: 5
workers: )" + std::to_string(workers) +
                           R"(
domain_base: 60
domain_span: 40
)" + extra;
  const std::string path = dir + "/spec.txtpb";
  std::ofstream(path) << text;
  return path;
}

ExitStatus run_tournament(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> argv{bin_dir() + "/pitwall-tournament"};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildProcess p(argv, log);
  return p.wait();
}

proto::TournamentReport report_of(const std::string& out) {
  return tournament::parse_report_json(read_file(out + "/report.json"));
}

int count_records(const std::string& out) {
  int n = 0;
  if (!fs::exists(out + "/races")) return 0;
  for (const auto& e : fs::directory_iterator(out + "/races")) n += fs::exists(e.path() / "result.json");
  return n;
}

// The one-node cluster for the duration of a test.
struct Cluster {
  bool up = false;
  std::string error;
  Cluster() {
    std::string output;
    const int rc = tournament::run_command({source("tools/slurm/start-cluster.sh")}, output);
    const auto at = output.find("export SLURM_CONF=");
    if (rc != 0 || at == std::string::npos) {
      error = output;
      return;
    }
    std::string conf = output.substr(at + 18);
    conf = conf.substr(0, conf.find('\n'));
    ::setenv("SLURM_CONF", conf.c_str(), 1);
    up = true;
  }
  ~Cluster() {
    std::string output;
    tournament::run_command({source("tools/slurm/stop-cluster.sh")}, output);
  }
};

}  // namespace

TEST_CASE("local and Slurm runs of one tournament give identical tables (lockstep, same seeds)") {
  const auto dir = out_dir("tournament-spec");
  const auto spec = small_spec(dir, 4, 2);
  const auto local = out_dir("tournament-local");
  const auto st = run_tournament({"--spec", spec, "--out", local}, dir + "/local.log");
  INFO(tail_file(dir + "/local.log", 30));
  REQUIRE(st.ok());
  const auto r = report_of(local);
  CHECK(r.scheduled() == 4);
  CHECK(r.finished() == 4);
  CHECK(r.failed() == 0);
  CHECK(r.missing() == 0);
  CHECK(count_records(local) == 4);
  REQUIRE(r.overall_size() == 2);
  for (const auto& row : r.overall()) {
    CHECK(row.races() == 4);
    CHECK_FALSE(row.planned());  // lane followers publish no plans
    CHECK(row.points_per_race() > 0);
  }
  // Every race is won by one team or tied: wins(a) + wins(b) + ties = races.
  CHECK(r.overall(0).wins() + r.overall(1).wins() + r.overall(0).ties() == 4);
  CHECK(r.overall(0).ties() == r.overall(1).ties());
  // The head to head of the one pairing on the one track says the same.
  REQUIRE(r.tracks_size() == 1);
  REQUIRE(r.tracks(0).head_to_head_size() == 1);
  const auto& h = r.tracks(0).head_to_head(0);
  CHECK(h.races() == 4);
  CHECK(h.wins_a() + h.wins_b() + h.ties() == 4);
  CHECK(h.ties() == r.overall(0).ties());
  // Points: the four positions share 10 + 7.5 + 6 + 4 = 27.5 per race when all finish.
  CHECK(r.overall(0).points_per_race() + r.overall(1).points_per_race() == doctest::Approx(27.5));
  for (const char* f : {"/report.md", "/report.csv", "/report.json", "/chart-oval.svg", "/schedule.json"})
    CHECK(fs::exists(local + f));
  CHECK(read_file(local + "/report.md").find("| controller | races | wins |") != std::string::npos);
  // Two workers ran at once on two different DDS domains.
  std::set<uint32_t> domains;
  for (const auto& e : fs::directory_iterator(local + "/races")) {
    proto::RaceRecord rec;
    REQUIRE(google::protobuf::util::JsonStringToMessage(read_file((e.path() / "result.json").string()), &rec).ok());
    domains.insert(rec.domain());
    CHECK(rec.status() == "finished");
    CHECK(rec.attempts() == 1);
    CHECK(fs::exists(e.path() / "race.replay"));
    CHECK(fs::exists(e.path() / "logs/server.log"));
  }
  CHECK(domains.size() == 2);

  if (std::getenv("PITWALL_SKIP_SLURM")) {
    MESSAGE("PITWALL_SKIP_SLURM is set: Slurm half skipped");
    return;
  }
  Cluster cluster;
  INFO(cluster.error);
  REQUIRE(cluster.up);
  const auto slurm = out_dir("tournament-slurm");
  const auto ss =
      run_tournament({"--spec", spec, "--out", slurm, "--backend", "slurm", "--poll", "0.5", "--slurm-timeout", "240"},
                     dir + "/slurm.log");
  INFO(tail_file(dir + "/slurm.log", 30));
  REQUIRE(ss.ok());
  CHECK(fs::exists(slurm + "/slurm/task.sh"));
  CHECK(count_records(slurm) == 4);
  const auto s = report_of(slurm);
  CHECK(s.finished() == 4);
  // Identical tables: the JSON report and the markdown are byte for byte the same.
  CHECK(read_file(slurm + "/report.json") == read_file(local + "/report.json"));
  CHECK(read_file(slurm + "/report.md") == read_file(local + "/report.md"));
  CHECK(read_file(slurm + "/report.csv") == read_file(local + "/report.csv"));
}

// A runner of `spec` into `out`, once it has recorded `n` races.
ChildProcess runner_after(const std::string& spec, const std::string& out, const std::string& log, int n) {
  ChildProcess runner({bin_dir() + "/pitwall-tournament", "--spec", spec, "--out", out}, log);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (count_records(out) < n && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(count_records(out) >= n);
  return runner;
}

// Processes whose command line names a race folder of `out` (read_proc: a
// process may exit while it is read).
int running_races(const std::string& out) {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string cmd = pitwall::read_proc(e.path().filename().string(), "cmdline");
    n += cmd.find(out + "/races/") != std::string::npos ? 1 : 0;
  }
  return n;
}

TEST_CASE("a runner killed mid-way (SIGKILL) resumes and every race is recorded exactly once") {
  const auto dir = out_dir("tournament-resume-spec");
  const auto spec = small_spec(dir, 6, 1);
  const auto out = out_dir("tournament-resume");
  {
    ChildProcess runner = runner_after(spec, out, dir + "/first.log", 2);
    ::kill(runner.pid(), SIGKILL);  // the runner only: its race's server and agents are left behind
    const auto st = runner.wait();
    CHECK(st.signal == SIGKILL);
  }
  const int before = count_records(out);
  CHECK(before < 6);
  const auto st = run_tournament({"--spec", spec, "--out", out}, dir + "/second.log");
  const std::string log = read_file(dir + "/second.log");
  INFO(log);
  REQUIRE(st.ok());
  CHECK(log.find(std::to_string(before) + " already done") != std::string::npos);
  CHECK(log.find("6 scheduled, 6 finished, 0 failed, 0 missing") != std::string::npos);
  CHECK(count_records(out) == 6);
  const auto r = report_of(out);
  CHECK(r.finished() == 6);
  CHECK(r.overall(0).races() == 6);
  CHECK(r.overall(1).races() == 6);
  CHECK(running_races(out) == 0);  // nothing of the killed run is still running
  // A third run has nothing to do.
  const auto again = run_tournament({"--spec", spec, "--out", out}, dir + "/third.log");
  CHECK(again.ok());
  CHECK(read_file(dir + "/third.log").find("this run: 0 raced (0 retried), 6 skipped as done") != std::string::npos);
}

TEST_CASE("a runner stopped by SIGTERM ends its races, exits 130 and resumes") {
  const auto dir = out_dir("tournament-stop-spec");
  const auto spec = small_spec(dir, 6, 1);
  const auto out = out_dir("tournament-stop");
  {
    ChildProcess runner = runner_after(spec, out, dir + "/first.log", 1);
    runner.signal(SIGTERM);
    const auto st = runner.wait();
    INFO(read_file(dir + "/first.log"));
    CHECK(st.code == 130);
    CHECK(read_file(dir + "/first.log").find("signal 15: stopping; unfinished races are abandoned") !=
          std::string::npos);
  }
  CHECK(running_races(out) == 0);  // its servers and agents ended with it
  const auto st = run_tournament({"--spec", spec, "--out", out}, dir + "/second.log");
  INFO(read_file(dir + "/second.log"));
  REQUIRE(st.ok());
  CHECK(count_records(out) == 6);
}

// A spec of two teams, the second `ghost` (text inside its teams { }).
std::string spec_with_ghost(const std::string& dir, const std::string& ghost) {
  const std::string path = dir + "/spec.txtpb";
  std::ofstream(path) << "name: \"broken\"\n"
                         "teams { name: \"ok\" controller: \"lane-follower\" }\n"
                         "teams { name: \"ghost\" " +
                             ghost +
                             " }\n"
                             "tracks { track: \"" +
                             source("tracks/oval.track") +
                             "\" laps: 1 time_limit_s: 60 }\n"
                             "races_per_pairing: 1\nworkers: 1\ndomain_base: 60\ndomain_span: 40\n";
  return path;
}

TEST_CASE("a race that cannot run is retried once, then recorded as failed with both attempts' logs") {
  const auto dir = out_dir("tournament-fail-spec");
  // The ghost team's agents exit at start: a misspelt parameter.
  const std::string path =
      spec_with_ghost(dir, "controller: \"lane-follower\" params { key: \"no-such-param\" value: \"1\" }");
  const auto out = out_dir("tournament-fail");
  const auto st = run_tournament({"--spec", path, "--out", out}, dir + "/run.log");
  INFO(read_file(dir + "/run.log"));
  CHECK(st.code == 2);  // finished with failed races
  const auto r = report_of(out);
  CHECK(r.scheduled() == 1);
  CHECK(r.failed() == 1);
  CHECK(r.finished() == 0);
  REQUIRE(r.failed_races_size() == 1);
  const std::string race = out + "/races/" + r.failed_races(0);
  proto::RaceRecord rec;
  REQUIRE(google::protobuf::util::JsonStringToMessage(read_file(race + "/result.json"), &rec).ok());
  CHECK(rec.status() == "failed");
  CHECK(rec.attempts() == 2);
  CHECK(rec.error().find("attempt 1:") != std::string::npos);
  CHECK(rec.error().find("attempt 2:") != std::string::npos);
  CHECK(fs::exists(race + "/attempt-1/logs"));
  CHECK(fs::exists(race + "/attempt-2/logs"));
  CHECK(read_file(dir + "/run.log").find("1 scheduled, 0 finished, 1 failed, 0 missing") != std::string::npos);
}

TEST_CASE("an unregistered controller is refused before any race runs, and an external team needs none") {
  const auto dir = out_dir("tournament-unknown-spec");
  const auto out = out_dir("tournament-unknown");
  const auto st = run_tournament({"--spec", spec_with_ghost(dir, "controller: \"no-such-controller\""), "--out", out},
                                 dir + "/run.log");
  const std::string log = read_file(dir + "/run.log");
  INFO(log);
  CHECK(st.code == 1);
  CHECK(log.find("unknown controller 'no-such-controller'") != std::string::npos);
  CHECK(count_records(out) == 0);
  // Marked external, the same team passes the check (--plan-only: nothing raced).
  const auto plan = run_tournament({"--spec", spec_with_ghost(dir, "controller: \"no-such-controller\" external: true"),
                                    "--out", out, "--plan-only"},
                                   dir + "/plan.log");
  CHECK(plan.ok());
}

TEST_CASE("teams without plans get plan metrics against the shadow planner, a recompute gives them again") {
  const auto dir = out_dir("tournament-shadow");
  const std::string spec = dir + "/spec.txtpb";
  std::ofstream(spec) << R"(
name: "shadow"
teams { name: "fixed" controller: "fixed-lqng" karts: 1 }
teams { name: "follower" controller: "lane-follower" karts: 1 }
tracks { track: ")" + source("tracks/oval.track") +
                             R"(" laps: 1 time_limit_s: 60 }
races_per_pairing: 2
base_seed: 3
workers: 2
domain_base: 60
domain_span: 40
shadow_iterations: 300
)";
  const auto out = dir + "/out";
  const auto st = run_tournament({"--spec", spec, "--out", out}, dir + "/run.log");
  INFO(tail_file(dir + "/run.log", 30));
  REQUIRE(st.ok());
  const auto first = report_of(out);
  REQUIRE(first.finished() == 2);
  CHECK(first.shadow_iterations() == 300);
  REQUIRE(first.overall_size() == 2);
  for (const auto& row : first.overall()) {
    INFO(row.team());
    CHECK_FALSE(row.planned());
    CHECK(row.shadow());
    CHECK(row.plan_samples() > 0);
    CHECK(std::isfinite(row.lane_distance()));
    CHECK(row.lane_distance() >= 0.0);
    CHECK(std::isfinite(row.velocity_difference()));
    CHECK(row.velocity_difference() > 0.0);  // bands of 1 m/s: the kart never drives a planned speed exactly
  }
  CHECK(read_file(out + "/report.md").find("*") != std::string::npos);
  CHECK(read_file(out + "/report.csv").find(",shadow\n") != std::string::npos);
  // Recomputed from the replays twice: the same numbers, bit for bit, as the run's own.
  const std::string json = read_file(out + "/report.json");
  for (int i = 0; i < 2; ++i) {
    const auto again = run_tournament({"--out", out, "--aggregate", "--recompute-metrics"},
                                      dir + "/recompute-" + std::to_string(i) + ".log");
    REQUIRE(again.ok());
    CHECK(read_file(out + "/report.json") == json);
  }
}
