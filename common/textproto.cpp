#include "common/textproto.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <filesystem>
#include <algorithm>
#include <fstream>
#include <sstream>

namespace pitwall {
namespace {

class Collector : public google::protobuf::io::ErrorCollector {
 public:
  explicit Collector(std::string origin) : origin_(std::move(origin)) {}
  void AddError(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override {
    if (first_.empty())
      first_ = origin_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
  void AddWarning(int, google::protobuf::io::ColumnNumber, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string origin_;
  std::string first_;
};

}  // namespace

void parse_text(const std::string& text, const std::string& origin, google::protobuf::Message& msg, bool require_all) {
  Collector errors(origin);
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.AllowPartialMessage(true);  // report missing required fields ourselves, by name
  if (!parser.ParseFromString(text, &msg)) {
    throw TextProtoError(errors.first().empty() ? origin + ": cannot parse" : errors.first());
  }
  if (!require_all) return;
  std::vector<std::string> missing;
  msg.FindInitializationErrors(&missing);
  if (!missing.empty()) {
    std::string names;
    for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
    throw TextProtoError(origin + ": missing required field(s): " + names);
  }
}

std::optional<std::string> unreadable(const std::string& path, std::uintmax_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) return path + ": cannot open file";
  if (fs::is_directory(status)) return path + ": is a directory, not a file";
  if (!fs::is_regular_file(status)) return path + ": not a regular file (a device, pipe or socket)";
  const auto size = fs::file_size(path, ec);
  if (ec || size > max_bytes) return path + ": larger than " + std::to_string(max_bytes >> 20) + " MiB";
  return std::nullopt;
}

std::string read_file(const std::string& path, std::uintmax_t max_bytes) {
  if (auto bad = unreadable(path, max_bytes)) throw TextProtoError(*bad);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TextProtoError(path + ": cannot open file");
  // Read at most one byte more than allowed: a file that grew since it was
  // looked at is refused, not read whole.
  std::string text;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);  // checked <= max_bytes above
  if (!ec) text.reserve(static_cast<size_t>(size));
  char buf[65536];
  while (in && text.size() <= max_bytes) {
    in.read(buf, static_cast<std::streamsize>(std::min<std::uintmax_t>(sizeof buf, max_bytes + 1 - text.size())));
    text.append(buf, static_cast<size_t>(in.gcount()));
  }
  if (text.size() > max_bytes) throw TextProtoError(path + ": larger than " + std::to_string(max_bytes >> 20) + " MiB");
  return text;
}

void parse_text_file(const std::string& path, google::protobuf::Message& msg) {
  parse_text(read_file(path), path, msg);
}

std::string to_text(const google::protobuf::Message& msg) {
  std::string out;
  google::protobuf::TextFormat::Printer printer;
  printer.PrintToString(msg, &out);
  return out;
}

}  // namespace pitwall
