// Replay files: ReplayRecord messages in protobuf's delimited format,
// written incrementally and flushed at least once a second so a crash loses
// at most the last second. finish() ends the file with a trailer holding the
// SHA-256 of everything before it; a reader tells a whole replay from one cut
// short (no trailer) or corrupted (a record that does not parse, a digest
// that does not match).
#pragma once

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "common/integrity.h"
#include "proto/replay.pb.h"

namespace pitwall {

class ReplayWriter {
 public:
  explicit ReplayWriter(const std::string& path, double flush_period_s = 1.0);  // throws std::runtime_error
  ~ReplayWriter();
  ReplayWriter(const ReplayWriter&) = delete;
  ReplayWriter& operator=(const ReplayWriter&) = delete;

  void write(const proto::ReplayRecord& record);
  void flush();
  // Writes the trailer and flushes; nothing may be written after it. A
  // writer destroyed without finish() leaves a replay readers call truncated.
  void finish();
  uint64_t records() const { return records_; }

 private:
  void append(const proto::ReplayRecord& record);
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::string buffer_;
  std::chrono::steady_clock::time_point last_flush_;
  std::chrono::duration<double> flush_period_;
  uint64_t records_ = 0;
  Sha256 sha_;
  bool finished_ = false;
};

class ReplayReader {
 public:
  explicit ReplayReader(const std::string& path);  // throws std::runtime_error
  // A replay held in memory.
  static ReplayReader from_bytes(std::string bytes);
  // The next record, false at the end or where the file is damaged. The
  // trailer is checked, not handed on.
  bool next(proto::ReplayRecord& record);
  // After next() returned false: the file ended without a trailer (cut
  // short, or written before replays had one).
  bool truncated() const { return truncated_; }
  // ... or holds bytes that are not a replay, or its digest does not match.
  bool corrupt() const { return !corrupt_.empty(); }
  bool damaged() const { return truncated() || corrupt(); }
  // What is wrong, in a sentence; empty when whole.
  std::string damage() const;

 private:
  ReplayReader() = default;
  bool fail(bool truncated, std::string why);
  void check_trailer(const proto::ReplayTrailer& trailer);
  std::string data_;
  size_t pos_ = 0;
  uint64_t records_ = 0;
  bool trailer_ = false;
  bool truncated_ = false;
  std::string corrupt_;
  Sha256 sha_;
};

}  // namespace pitwall
