#include <stdexcept>

#include "agents/controller.h"

namespace pitwall {

Registry& Registry::instance() {
  static Registry registry;
  return registry;
}

void Registry::add(const std::string& name, const std::string& description, ControllerFactory factory) {
  if (!entries_.emplace(name, Entry{description, std::move(factory)}).second)
    throw std::logic_error("controller '" + name + "' registered twice");
}

Controller Registry::make(const std::string& name, ControllerContext& ctx) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) {
    std::string known;
    for (const auto& [n, e] : entries_) known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown controller '" + name + "' (known: " + known + ")");
  }
  Controller c = it->second.factory(ctx);
  if (!c.tracker) throw std::logic_error("controller '" + name + "' built without a tracker");
  return c;
}

std::vector<std::pair<std::string, std::string>> Registry::list() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [n, e] : entries_) out.emplace_back(n, e.description);
  return out;
}

Controller make_controller(const Track& track, const proto::RaceConfig& config, int kart_index) {
  const auto& kart = config.karts(kart_index);
  Params params(kart.params(), "karts[" + std::to_string(kart_index) + "] (" + kart.controller() + ")");
  ControllerContext ctx{track, config, kart, kart_index, params};
  Controller c = Registry::instance().make(kart.controller(), ctx);
  params.check_all_used();
  return c;
}

}  // namespace pitwall
