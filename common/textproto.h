// Reading and writing protobuf text format files (configs, tracks) with
// errors that name the file, line and column.
#pragma once

#include <google/protobuf/message.h>

#include <stdexcept>
#include <string>

namespace pitwall {

class TextProtoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses `text` into `msg`; `origin` (a path) prefixes error messages as
// "origin:line:col: message". Missing required fields are errors naming them
// unless `require_all` is false (the caller checks them itself).
void parse_text(const std::string& text, const std::string& origin, google::protobuf::Message& msg,
                bool require_all = true);
void parse_text_file(const std::string& path, google::protobuf::Message& msg);
std::string to_text(const google::protobuf::Message& msg);
std::string read_file(const std::string& path);  // throws TextProtoError naming the path

}  // namespace pitwall
