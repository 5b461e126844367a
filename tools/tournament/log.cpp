#include "tools/tournament/log.h"

namespace pitwall::tournament {

spdlog::logger& tlog() {
  static const std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::default_logger()->clone("tournament");
    l->set_level(spdlog::default_logger()->level());
    return l;
  }();
  return *logger;
}

}  // namespace pitwall::tournament
