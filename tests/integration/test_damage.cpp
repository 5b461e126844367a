// Damage is never silent: a replay with bit flips or cut in half and a
// record edited by hand are refused (exit 3, the damage named) by every tool
// that reads them (pitwall-render, pitwall-view --replay, pitwall-tournament
// --aggregate [--recompute-metrics]) and read as far as they go with
// --accept-damaged.
#include <doctest/doctest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "common/integrity.h"
#include "common/textproto.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;
namespace fs = std::filesystem;

namespace {

std::string spec_file(const std::string& dir) {
  const std::string path = dir + "/spec.txtpb";
  std::ofstream(path) << R"(name: "damage"
teams { name: "a" controller: "lane-follower" karts: 1 }
teams { name: "b" controller: "lane-follower" karts: 1 params { key: "lane" value: "0" } }
tracks { track: ")" + source("tracks/oval.track") +
                             R"(" laps: 1 time_limit_s: 60 }
races_per_pairing: 1
workers: 1
domain_base: 110
domain_span: 4
)";
  return path;
}

ExitStatus run(const std::string& prog, std::vector<std::string> args, const std::string& log) {
  args.insert(args.begin(), bin_dir() + "/" + prog);
  ChildProcess p(args, log);
  return p.wait();
}

void write(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

// pitwall-view serves a replay it accepts until stopped: true when it got
// as far as serving.
bool view_serves(const std::string& replay, const std::string& log) {
  ChildProcess p({bin_dir() + "/pitwall-view", "--replay", replay, "--port", "0", pitwall::kAcceptDamagedFlag}, log);
  for (int i = 0; i < 300; ++i) {
    if (p.poll()) return false;
    if (fs::exists(log) && read_file(log).find("replay at") != std::string::npos) {
      p.terminate();
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

}  // namespace

TEST_CASE("damaged replays and records are refused by every tool, and read with --accept-damaged") {
  const auto out = out_dir("damage");
  REQUIRE(run("pitwall-tournament", {"--spec", spec_file(out), "--out", out}, out + "/tournament.log").ok());
  std::string race_dir;
  for (const auto& e : fs::directory_iterator(out + "/races")) race_dir = e.path().string();
  const std::string replay = race_dir + "/race.replay", record = race_dir + "/result.json";
  const std::string whole = read_file(replay, kMaxDataFileBytes), whole_record = read_file(record);
  const std::vector<std::string> aggregate{"--aggregate", "--recompute-metrics", "--out", out};
  auto accepting = [](std::vector<std::string> args) {
    args.push_back(kAcceptDamagedFlag);
    return args;
  };

  // Whole files pass everywhere.
  CHECK(run("pitwall-render", {"--replay", replay, "--out", out + "/whole.svg"}, out + "/render-whole.log").ok());
  CHECK(run("pitwall-tournament", aggregate, out + "/aggregate-whole.log").ok());

  std::string flipped = whole;
  for (size_t i = 1; i <= 8; ++i) {
    char& c = flipped[flipped.size() * i / 10];
    c = static_cast<char>(c ^ (1 << (i % 8)));
  }
  const std::vector<std::pair<std::string, std::string>> damaged{{"flipped", flipped},
                                                                 {"halved", whole.substr(0, whole.size() / 2)}};
  for (const auto& entry : damaged) {
    const std::string& name = entry.first;  // not a binding: INFO's lambda captures it (clang < 16)
    const std::string& bytes = entry.second;
    INFO(name);
    const std::string path = out + "/" + name + ".replay", log = out + "/" + name;
    write(path, bytes);
    const auto refused = run("pitwall-render", {"--replay", path, "--out", log + ".svg"}, log + "-render.log");
    CHECK(refused.code == 3);
    const std::string said = read_file(log + "-render.log");
    CHECK((said.find("corrupt replay") != std::string::npos || said.find("truncated replay") != std::string::npos));
    CHECK(run("pitwall-render", accepting({"--replay", path, "--out", log + ".svg"}), log + "-render2.log").ok());
    CHECK(run("pitwall-view", {"--replay", path, "--port", "0"}, log + "-view.log").code == 3);
    CHECK(view_serves(path, log + "-view2.log"));
    write(replay, bytes);
    CHECK(run("pitwall-tournament", aggregate, log + "-aggregate.log").code == 3);
    CHECK(read_file(log + "-aggregate.log").find(replay) != std::string::npos);
    CHECK(run("pitwall-tournament", accepting(aggregate), log + "-aggregate2.log").ok());
    write(replay, whole);
    write(record, whole_record);  // the accepted recompute rewrote it
  }

  // A record edited by hand: one more point for the first team.
  const auto at = whole_record.find("\"points\": ");
  REQUIRE(at != std::string::npos);
  std::string edited = whole_record;
  edited.insert(at + 10, "1");
  write(record, edited);
  const std::vector<std::string> report{"--aggregate", "--out", out};
  CHECK(run("pitwall-tournament", report, out + "/edited.log").code == 3);
  CHECK(read_file(out + "/edited.log").find("digest mismatch") != std::string::npos);
  CHECK(run("pitwall-tournament", accepting(report), out + "/edited2.log").ok());
  write(record, whole_record);
  CHECK(run("pitwall-tournament", report, out + "/restored.log").ok());

  // And a race's results.json edited by hand is refused by its readers.
  std::string results = read_file(race_dir + "/results.json");
  const auto time = results.find("\"race_time\": ");
  REQUIRE(time != std::string::npos);
  results.insert(time + 13, "1");
  write(out + "/results-edited.json", results);
  CHECK_THROWS_AS(load_results_json(out + "/results-edited.json"), DamagedFile);
  CHECK_NOTHROW(load_results_json(race_dir + "/results.json"));
}
