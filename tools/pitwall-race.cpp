// pitwall-race --config F --out DIR: one whole race as separate processes
// (server + one agent per kart over DDS), then the results and a picture.
// External karts (KartConfig.external, controller "human") are not started:
// it prints the command their owners would run and waits for them.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "common/cli.h"
#include "agents/controller.h"
#include "common/config.h"
#include "common/log.h"
#include "tools/lib/launch.h"

int main(int argc, char** argv) try {
  CLI::App app{"pitwall race launcher: server + agents as processes, results, SVG"};
  pitwall::LaunchOptions opt;
  app.add_option("--config", opt.config_path, "race config (text format)")->required();
  app.add_option("--out", opt.out_dir, "output folder (results.json, race.replay, race.svg, logs/)");
  pitwall::cli::add_domain(app, opt.domain);
  app.add_option("--bin-dir", opt.bin_dir, "folder of pitwall-server and pitwall-agent (default: beside this program)");
  app.add_option("--timeout", opt.timeout_s, "wall-clock limit for the whole race, seconds");
  app.add_option("--netns", opt.netns,
                 "across rehearsed hosts: server in namespace NETNS-h0, agent i in NETNS-h(i+1) (tools/netns.sh up)");
  pitwall::cli::add_log_level(app, opt.log_level, "log level of the children");
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("race");
  std::vector<std::string> registered;
  for (const auto& [name, what] : pitwall::Registry::instance().list()) registered.push_back(name);
  pitwall::check_controllers(pitwall::load_race_config(opt.config_path), registered);
  const auto r = pitwall::launch_race(opt);
  if (r.results.karts_size() > 0) std::fputs(pitwall::format_results(r.results).c_str(), stdout);
  if (!r.ok) {
    spdlog::error("{}", r.error);
    return 1;
  }
  std::printf("  wrote %s/results.json, %s/race.replay, %s/race.svg\n", opt.out_dir.c_str(), opt.out_dir.c_str(),
              opt.out_dir.c_str());
  return 0;
} catch (const std::exception& e) {  // the options' set-up and the run
  spdlog::error("{}", e.what());
  return 1;
}
