// pitwall-agent --config F --kart K: one kart's agent process.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/cli.h"
#include "agents/agent.h"
#include "agents/controller.h"
#include "common/config.h"
#include "common/log.h"
#include "common/scheduling.h"

int main(int argc, char** argv) try {
  CLI::App app{"pitwall agent: drives one kart of a race"};
  std::string config_path, level = "info";
  uint32_t kart = 0;
  int domain = -1;
  bool list = false;
  pitwall::AgentOptions options;
  app.add_option("--config", config_path, "race config (text format)");
  app.add_option("--kart", kart, "kart id to drive");
  pitwall::cli::add_domain(app, domain);
  app.add_option("--server-timeout", options.server_timeout_s, "seconds without state before giving up");
  pitwall::cli::add_log_level(app, level);
  app.add_flag("--list-controllers", list, "print the registered controllers, their parts and parameters, and exit");
  CLI11_PARSE(app, argc, argv);
  if (list) {
    std::fputs(pitwall::Registry::instance().describe().c_str(), stdout);
    return 0;
  }
  pitwall::init_logging("kart" + std::to_string(kart), level);
  if (config_path.empty()) throw pitwall::ConfigError("--config is required");
  auto config = pitwall::load_race_config(config_path);
  if (domain >= 0) config.mutable_transport()->set_domain(static_cast<uint32_t>(domain));
  const auto track = pitwall::Track::load(config.track());
  options.kart_id = kart;
  pitwall::sched::enter_race_priority(config, "kart " + std::to_string(kart));
  return pitwall::run_agent(config, track, options);
} catch (const std::exception& e) {
  spdlog::error("{}", e.what());
  return 1;
}
