// pitwall-server --config F: the authoritative race server.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "common/cli.h"
#include "common/config.h"
#include "common/log.h"
#include "common/scheduling.h"
#include "server/race_server.h"

int main(int argc, char** argv) try {
  CLI::App app{"pitwall server: runs one race"};
  std::string config_path, level = "info";
  int domain = -1;
  pitwall::ServerOptions options;
  bool no_replay = false, check = false;
  app.add_option("--config", config_path, "race config (text format)")->required();
  app.add_option("--out", options.out_dir, "folder for results.json and race.replay");
  pitwall::cli::add_domain(app, domain);
  app.add_flag("--no-replay", no_replay, "do not write race.replay");
  app.add_flag("--check", check, "load and check the config and its track, print their sizes, race nothing");
  pitwall::cli::add_log_level(app, level);
  CLI11_PARSE(app, argc, argv);
  options.write_replay = !no_replay;
  pitwall::proto::RaceConfig config;
  try {
    pitwall::init_logging("server", level);
    config = pitwall::load_race_config(config_path);
    if (domain >= 0) config.mutable_transport()->set_domain(static_cast<uint32_t>(domain));
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return pitwall::kServerConfigError;
  }
  try {
    const auto track = pitwall::Track::load(config.track());
    if (check) {
      std::printf("%s: %d karts; track %s: %.1f m, %d checkpoints, %zu wall points a side\n", config_path.c_str(),
                  config.karts_size(), track.name().c_str(), track.length(), track.num_checkpoints(),
                  track.polyline(track.width() / 2).size());
      return 0;
    }
    pitwall::sched::enter_race_priority(config, "server");
    pitwall::proto::Results results;
    return pitwall::run_server(config, track, options, results);
  } catch (const pitwall::TrackError& e) {
    spdlog::error("{}", e.what());
    return pitwall::kServerConfigError;
  }
} catch (const std::exception& e) {
  spdlog::error("{}", e.what());
  return pitwall::kServerError;
}
