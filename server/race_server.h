// The authoritative race server: waits for every kart's agent to join, steps
// the race simulation, publishes world state over DDS, applies controls
// (validated; bad ones are counted and logged), and writes the replay and
// the results.
#pragma once

#include <string>

#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/results.pb.h"

namespace pitwall {

struct ServerOptions {
  std::string out_dir = ".";  // results.json and race.replay go here
  bool write_replay = true;
};

// Exit codes of the server process.
enum ServerExit { kServerOk = 0, kServerError = 1, kServerConfigError = 2, kServerNeverStarted = 3 };

// Runs one race to its end. Fills `results` (also when the race never
// started, with completed = false and the reason in error).
ServerExit run_server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options,
                      proto::Results& results);

}  // namespace pitwall
