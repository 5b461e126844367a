// Range checks of the files people write, from the ranges declared in the
// schemas ((pitwall.proto.range) options, proto/limits.proto): one walk over
// any message instead of a hand-written check per field.
#pragma once

#include <google/protobuf/message.h>

#include <optional>
#include <string>
#include <vector>

namespace pitwall {

// The first numeric field of `msg` (set or defaulted, nested messages and
// repeated elements included) outside its declared range, as
// "physics.mass: 1e+308 is outside [1, 100000]"; nullopt when all are in range.
std::optional<std::string> range_violation(const google::protobuf::Message& msg);

// Paths of the numeric fields reachable from `type` that declare no range, and
// of the repeated fields that declare no max_count (a test keeps this empty for
// every file type, so no field is forgotten).
std::vector<std::string> fields_without_range(const google::protobuf::Descriptor& type);

}  // namespace pitwall
