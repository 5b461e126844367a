// JSON of protobuf messages, the one conversion behind every JSON file and
// stream the project writes or reads (results.json, records, reports,
// training logs, the live view). Field names are the .proto names.
#pragma once

#include <google/protobuf/message.h>

#include <string>
#include <string_view>

namespace pitwall {

struct JsonStyle {
  bool pretty = false;    // indented, a field a line
  bool defaults = false;  // print fields left at their defaults too
};

// Throws std::runtime_error naming the message type if it cannot be encoded.
std::string to_json(const google::protobuf::Message& msg, JsonStyle style = {});

// Parses `json` into `msg` (cleared first). Throws std::runtime_error
// "<what>: <reason>" on anything that is not that message's JSON.
void parse_json(std::string_view json, google::protobuf::Message& msg, const std::string& what);

}  // namespace pitwall
