// The tournament's own logger: its progress lines stay at info while the
// default logger (launch_race's per-race "started server ..." lines) can be
// quieter.
#pragma once

#include <spdlog/spdlog.h>

#include <memory>

namespace pitwall::tournament {

// A clone of the default logger, made at the first call (after init_logging).
spdlog::logger& tlog();

}  // namespace pitwall::tournament
