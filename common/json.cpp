#include "common/json.h"

#include <google/protobuf/util/json_util.h>

#include <stdexcept>

namespace pitwall {

std::string to_json(const google::protobuf::Message& msg, JsonStyle style) {
  google::protobuf::util::JsonPrintOptions opts;
  opts.add_whitespace = style.pretty;
  opts.always_print_primitive_fields = style.defaults;
  opts.preserve_proto_field_names = true;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(msg, &json, opts);
  if (!status.ok())
    throw std::runtime_error("cannot encode " + msg.GetTypeName() + " as JSON: " + std::string(status.message()));
  return json;
}

void parse_json(std::string_view json, google::protobuf::Message& msg, const std::string& what) {
  msg.Clear();
  const auto status = google::protobuf::util::JsonStringToMessage(json, &msg);
  if (!status.ok()) throw std::runtime_error(what + ": " + std::string(status.message()));
}

}  // namespace pitwall
