// pitwall-generalise as a user runs it: a real solo race (server + agent over
// DDS) into results.csv and report.md, a run whose agent binary cannot
// start, which fails that race, not the run, and a run stopped by SIGTERM.
#include <doctest/doctest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/race_harness.h"
#include "tools/lib/process.h"

namespace fs = std::filesystem;
using namespace pitwall;
using namespace pitwall::testing;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// pitwall-generalise from `bin`: lane-follower alone on the oval, `seeds`
// races of `laps` laps.
std::vector<std::string> generalise_argv(const std::string& bin, const std::string& out, int seeds, int laps) {
  return {bin + "/pitwall-generalise",
          "--out",
          out,
          "--controllers",
          "lane-follower",
          "--tracks",
          "0",
          "--complex",
          "",
          "--track",
          source("tracks/oval.track"),
          "--seeds",
          std::to_string(seeds),
          "--laps",
          std::to_string(laps),
          "--workers",
          "1",
          "--domain",
          "190"};
}
ExitStatus generalise(const std::string& bin, const std::string& out) {
  ChildProcess p(generalise_argv(bin, out, 1, 1), out + ".log");
  return p.wait();
}

}  // namespace

TEST_CASE("pitwall-generalise races a controller alone and reports it") {
  const std::string out = out_dir("generalise");
  const ExitStatus st = generalise(bin_dir(), out);
  CHECK(st.code == 0);
  const std::vector<std::vector<std::string>> rows = csv_rows(out + "/results.csv");
  REQUIRE(rows.size() == 2);  // the header and one race
  REQUIRE(rows[0].size() >= 6);
  CHECK(rows[0][4] == "finished");
  CHECK(rows[1][0] == "lane-follower");
  CHECK(rows[1][1] == "oval");
  CHECK(rows[1][4] == "1");
  CHECK(std::stod(rows[1][5]) > 10.0);  // a lap of the oval takes about 18 s
  CHECK(read_text(out + "/report.md").find("| lane-follower | 1 of 1 |") != std::string::npos);
}

TEST_CASE("a pitwall-generalise race whose agent cannot start fails, the run reports it and exits 2") {
  // A bin folder with the real server and a pitwall-agent that is no program.
  const std::string bin = out_dir("generalise-broken-bin");
  fs::copy_file(bin_dir() + "/pitwall-generalise", bin + "/pitwall-generalise");
  fs::create_symlink(bin_dir() + "/pitwall-server", bin + "/pitwall-server");
  std::ofstream(bin + "/pitwall-agent") << "not a program\n";
  fs::permissions(bin + "/pitwall-agent", fs::perms::owner_read | fs::perms::owner_write);
  const std::string out = out_dir("generalise-broken");
  const ExitStatus st = generalise(bin, out);
  CHECK(st.code == 2);  // not killed by an uncaught exception in a worker
  const std::string log = read_text(out + ".log");
  CAPTURE(log);
  CHECK(log.find("cannot start " + bin + "/pitwall-agent") != std::string::npos);
  CHECK(log.find("1 races failed to run") != std::string::npos);
  CHECK(read_text(out + "/report.md").find("lane-follower") != std::string::npos);
}

TEST_CASE("SIGTERM stops pitwall-generalise with exit 130 and ends the race in progress") {
  const std::string out = out_dir("generalise-stopped");
  ChildProcess p(generalise_argv(bin_dir(), out, 3, 20), out + ".log");  // 3 races of 20 laps
  std::string log;
  for (int i = 0; i < 200 && log.find("started server (pid ") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    log = read_text(out + ".log");
  }
  const auto at = log.find("started server (pid ");
  REQUIRE(at != std::string::npos);
  const std::string server_pid = log.substr(at + 20, log.find(')', at) - at - 20);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  p.signal(SIGTERM);
  const ExitStatus st = p.wait();
  CHECK(st.code == 130);
  log = read_text(out + ".log");
  CAPTURE(log);
  CHECK(log.find("signal 15: stopping") != std::string::npos);
  CHECK(log.find("[1/3]") == std::string::npos);  // the race it ended is no result
  // The server of the race in progress is gone (ended, then reaped by init).
  bool gone = false;
  for (int i = 0; i < 40 && !gone; ++i) {
    gone = !fs::exists("/proc/" + server_pid);
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  CHECK(gone);
}
