// Telling a damaged file from a whole one. Replays end with a trailer record
// holding the SHA-256 of every byte before it (common/replay.h); records
// (results.json, a tournament's result.json) hold in their `digest` field the
// SHA-256 of their content. SHA-256 (OpenSSL's libcrypto), not a CRC: a CRC
// finds bit flips but a hand edit can be made to keep it (four chosen bytes),
// while no edit that keeps a SHA-256 is known. It is no signature: someone
// who edits a file on purpose can also recompute its digest.
//
// Every tool that reads a replay or a record refuses a damaged one (exit
// non-zero) unless given kAcceptDamagedFlag, then warns and goes on with what
// it could read.
#pragma once

#include <google/protobuf/message.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

struct evp_md_ctx_st;

namespace pitwall {

inline constexpr const char* kAcceptDamagedFlag = "--accept-damaged";
inline constexpr const char* kAcceptDamagedHelp =
    "go on with a truncated or corrupt replay or record (warned), instead of refusing it";

class DamagedFile : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The exit status of a tool stopped by `e`: 3 for a DamagedFile (a refused
// truncated or corrupt file), 1 for anything else.
int failure_exit(const std::exception& e);

// `path` is damaged (`what`): throws DamagedFile saying so, or, when
// `accept`, logs it as a warning and returns.
void on_damage(const std::string& path, const std::string& what, bool accept);

// SHA-256, fed in pieces.
class Sha256 {
 public:
  Sha256();
  void update(std::string_view bytes);
  std::string digest() const;  // the 32 raw bytes of what was fed so far

 private:
  std::unique_ptr<evp_md_ctx_st, void (*)(evp_md_ctx_st*)> ctx_;
};

std::string hex(std::string_view bytes);

// A record's content digest: the hex SHA-256 of its canonical JSON (compact,
// proto field names, defaults left out) with its `digest` field cleared.
// JSON rather than the binary form: a double read back from JSON prints the
// same (NaN included), so the digest survives the round trip exactly.
std::string content_digest(const google::protobuf::Message& record);
// Sets the record's `digest` field (a string field named "digest").
void seal(google::protobuf::Message& record);
// Empty when the record's digest matches its content; else what is wrong.
std::string seal_problem(const google::protobuf::Message& record);

}  // namespace pitwall
