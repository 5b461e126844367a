// The command-line options every pitwall program spells the same way (CLI11).
#pragma once

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <string>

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

}  // namespace pitwall::cli
