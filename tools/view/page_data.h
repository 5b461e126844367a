// What the page receives, as JSON: protobuf messages in protobuf's JSON
// mapping (field names as in the .proto files) and the race description
// (config with every kart's display name and the points table filled in).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/json.h"
#include "proto/config.pb.h"

namespace pitwall::view {

using pitwall::to_json;  // compact, the .proto field names

// {"source": "live"|"replay", "drive": [kart ids driven from the page],
//  "config": the race config with names and rules.points filled in}.
std::string race_json(const proto::RaceConfig& config, const std::string& source, const std::vector<uint32_t>& drive);

}  // namespace pitwall::view
