// Launching a whole race as separate processes: one server, one agent per
// kart, all on the config's (or the given) DDS domain.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "proto/config.pb.h"
#include "proto/results.pb.h"

namespace pitwall {

struct LaunchOptions {
  std::string config_path;
  std::string out_dir = "out/race";
  int domain = -1;      // -1: the config's
  std::string bin_dir;  // where pitwall-server / pitwall-agent live; empty: beside this executable
  std::string log_level = "info";
  double timeout_s = 0;  // wall-clock guard for the whole race; 0: derived from the config
  bool render = true;    // write race.svg
  // Across (rehearsed) hosts: the server in namespace NETNS-h0, the agent of
  // the i-th started kart in NETNS-h(i+1), each on interface NETNSv
  // (tools/netns.sh up makes them; $PITWALL_DDS_PEERS passes through).
  std::string netns;
};

struct LaunchResult {
  bool ok = false;    // the race ran to its end and no process failed
  std::string error;  // what went wrong otherwise
  proto::Results results;
};

// Starts the server and an agent for every kart that is not external
// (is_external), waits for the race to end and collects the results. External
// karts are waited for: the server's timing.join_timeout_s applies.
LaunchResult launch_race(const LaunchOptions& options);

// Which karts a launcher waits for instead of starting, and the command an
// owner would run for each (the example agent's, examples/c-agent, with the
// race's Cyclone configuration, in `bin_dir`); empty when every kart is started.
std::string external_karts_notice(const proto::RaceConfig& config, uint32_t domain, const std::string& bin_dir);

// One controller alone on a track (pitwall-solo, pitwall-generalise): a
// lockstep race of kart 1, team 1, whose initial tyre wear is drawn from
// U(wear_min, wear_max) with the seed (so deterministic controllers meet
// different grip too).
struct SoloRace {
  std::string controller;
  std::map<std::string, std::string> params;
  std::string track;  // made absolute
  int laps = 3;
  double time_limit_s = 150.0;
  uint64_t seed = 1;
  int domain = 160;
  double wear_min = 0.0, wear_max = 0.6;
};
// The race's config; `wear` receives the drawn initial wear.
proto::RaceConfig solo_config(const SoloRace& race, double& wear);
// Writes `config` to DIR/race.race (DIR created) and races it there: logs,
// replay and results in DIR.
LaunchResult launch_in(const proto::RaceConfig& config, const std::string& dir, const std::string& log_level);

// Results files (protobuf JSON mapping).
// Throws DamagedFile when it does not parse or its digest does not match.
proto::Results load_results_json(const std::string& path);
// The finishing order, team points and violations as a terminal table.
std::string format_results(const proto::Results& results);

}  // namespace pitwall
