#include <stdexcept>

#include "agents/controller.h"

namespace pitwall {

Registry& Registry::instance() {
  static Registry registry;
  return registry;
}

void Registry::add(ControllerSpec spec, ControllerFactory factory) {
  const std::string name = spec.name;
  if (!entries_.emplace(name, Entry{std::move(spec), std::move(factory)}).second)
    throw std::logic_error("controller '" + name + "' registered twice");
}

const ControllerSpec& Registry::spec(const std::string& name) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) {
    std::string known;
    for (const auto& [n, e] : entries_) known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown controller '" + name + "' (known: " + known + ")");
  }
  return it->second.spec;
}

Controller Registry::make(const std::string& name, const Track& track, const proto::RaceConfig& config,
                          int kart_index) const {
  const ControllerSpec& s = spec(name);
  const auto& kart = config.karts(kart_index);
  const Params params(kart.params(), "karts[" + std::to_string(kart_index) + "] (" + name + ")", s.parts);
  ControllerContext ctx{track, config, kart, kart_index, params};
  Controller c = entries_.at(name).factory(ctx);
  if (!c.tracker) throw std::logic_error("controller '" + name + "' built without a tracker");
  return c;
}

std::vector<std::pair<std::string, std::string>> Registry::list() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [n, e] : entries_) out.emplace_back(n, e.spec.doc);
  return out;
}

std::string Registry::describe() const {
  std::string out;
  for (const auto& [n, e] : entries_) {
    out += n + ": " + e.spec.doc + "\n";
    for (const PartSpec* part : e.spec.parts) out += pitwall::describe(*part);
  }
  return out;
}

Controller make_controller(const Track& track, const proto::RaceConfig& config, int kart_index) {
  return Registry::instance().make(config.karts(kart_index).controller(), track, config, kart_index);
}

}  // namespace pitwall
