#include "tools/view/page_data.h"

#include <stdexcept>

#include "common/config.h"
#include "server/referee.h"

namespace pitwall::view {

std::string race_json(const proto::RaceConfig& config, const std::string& source, const std::vector<uint32_t>& drive) {
  proto::RaceConfig filled = config;
  for (auto& k : *filled.mutable_karts()) k.set_name(kart_name(k));
  auto* rules = filled.mutable_rules();
  if (rules->points_size() == 0)
    for (int p = 1; p <= filled.karts_size(); ++p) rules->add_points(sim::points_for_position(config.rules(), p));
  std::string ids;
  for (const auto id : drive) ids += (ids.empty() ? "" : ",") + std::to_string(id);
  return "{\"source\":\"" + source + "\",\"drive\":[" + ids + "],\"config\":" + to_json(filled) + "}";
}

}  // namespace pitwall::view
