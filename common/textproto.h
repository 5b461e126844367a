// Reading and writing protobuf text format files (configs, tracks) with
// errors that name the file, line and column.
#pragma once

#include <google/protobuf/message.h>

#include <cstdint>
#include <optional>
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
// Files are read whole, so their size is capped: text files people write
// (configs, tracks, specs) are small; replays and policies may be larger.
// /dev/zero or a directory is refused at once.
constexpr std::uintmax_t kMaxTextFileBytes = std::uintmax_t{16} << 20;
constexpr std::uintmax_t kMaxDataFileBytes = std::uintmax_t{4} << 30;
// Why `path` cannot be read whole ("PATH: is a directory, not a file", missing,
// not a regular file, larger than `max_bytes`); nullopt when it can.
std::optional<std::string> unreadable(const std::string& path, std::uintmax_t max_bytes = kMaxTextFileBytes);
// A regular file of at most `max_bytes`; throws TextProtoError with
// unreadable()'s reason.
std::string read_file(const std::string& path, std::uintmax_t max_bytes = kMaxTextFileBytes);

}  // namespace pitwall
