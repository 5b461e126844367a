// Helpers for integration tests: configs written to temporary files, races
// launched as real processes (server + agents over DDS on loopback).
#pragma once

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/replay.h"
#include "common/textproto.h"
#include "tools/lib/launch.h"

namespace pitwall::testing {

inline std::string source(const std::string& rel) { return std::string(PITWALL_SOURCE_DIR) + "/" + rel; }
inline std::string bin_dir() { return std::string(PITWALL_BINARY_DIR) + "/bin"; }
inline std::string out_dir(const std::string& name) {
  const std::string d = std::string(PITWALL_BINARY_DIR) + "/test-out/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Writes `config` (track path already absolute) to DIR/race.race.
inline std::string write_config(const proto::RaceConfig& config, const std::string& dir) {
  const std::string path = dir + "/race.race";
  std::ofstream(path) << to_text(config);
  return path;
}

inline LaunchResult race(const std::string& config_path, const std::string& out, int domain) {
  LaunchOptions opt;
  opt.config_path = config_path;
  opt.out_dir = out;
  opt.domain = domain;
  opt.bin_dir = bin_dir();
  opt.timeout_s = 240;
  return launch_race(opt);
}

// Every record of a replay, with the counts of refused messages cleared
// (bad input is counted there; everything else must be the same).
inline std::vector<std::string> records_without_rejections(const std::string& path) {
  std::vector<std::string> out;
  ReplayReader reader(path);
  proto::ReplayRecord rec;
  while (reader.next(rec)) {
    if (rec.has_results()) rec.mutable_results()->mutable_rejected()->Clear();
    out.push_back(rec.SerializeAsString());
  }
  CHECK_FALSE(reader.damaged());
  return out;
}

}  // namespace pitwall::testing
