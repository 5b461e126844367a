// The command-line options every pitwall program spells the same way (CLI11).
#pragma once

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <vector>

#include "proto/config.pb.h"
#include "proto/limits.pb.h"

namespace pitwall::cli {

// --domain: a DDS domain id, checked against the range that proto/config.proto
// declares for transport.domain.
inline CLI::Option* add_domain(CLI::App& app, int& domain,
                               const std::string& what = "DDS domain id (overrides the config)") {
  const auto& range = proto::Transport::descriptor()->FindFieldByName("domain")->options().GetExtension(proto::range);
  return app.add_option("--domain", domain, what)
      ->check(CLI::Range(static_cast<int>(range.min()), static_cast<int>(range.max())));
}

// --log-level: one of spdlog's level names, refused at parse time otherwise.
inline CLI::Option* add_log_level(CLI::App& app, std::string& level,
                                  const std::string& what = "trace, debug, info, warn, error") {
  const CLI::Validator known(
      [](const std::string& name) {
        const bool ok = spdlog::level::from_str(name) != spdlog::level::off || name == "off";
        return ok ? std::string() : "unknown log level '" + name + "'";
      },
      "LEVEL");
  return app.add_option("--log-level", level, what)->check(known);
}

// A controller's parameters from the command line: controller -> key -> value.
using ControllerParams = std::map<std::string, std::map<std::string, std::string>>;

// --param CONTROLLER:key=value (repeatable) into `params`; anything else is
// refused at parse time.
inline CLI::Option* add_controller_params(
    CLI::App& app, ControllerParams& params,
    const std::string& what = "CONTROLLER:key=value, a controller's parameter (repeatable)") {
  const CLI::Validator form(
      [](const std::string& p) {
        const auto colon = p.find(':'), eq = p.find('=');
        const bool ok = colon != std::string::npos && colon > 0 && eq != std::string::npos && eq > colon + 1;
        return ok ? std::string() : "expected CONTROLLER:key=value, got '" + p + "'";
      },
      "CONTROLLER:key=value");
  auto store = [&params](const std::vector<std::string>& all) {
    for (const auto& p : all) {
      const auto colon = p.find(':'), eq = p.find('=');
      params[p.substr(0, colon)][p.substr(colon + 1, eq - colon - 1)] = p.substr(eq + 1);
    }
  };
  return app.add_option_function<std::vector<std::string>>("--param", store, what)->check(form);
}

}  // namespace pitwall::cli
