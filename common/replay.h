// Replay files: ReplayRecord messages in protobuf's delimited format,
// written incrementally and flushed at least once a second so a crash loses
// at most the last second.
#pragma once

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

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
  uint64_t records() const { return records_; }

 private:
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::string buffer_;
  std::chrono::steady_clock::time_point last_flush_;
  std::chrono::duration<double> flush_period_;
  uint64_t records_ = 0;
};

class ReplayReader {
 public:
  explicit ReplayReader(const std::string& path);  // throws std::runtime_error
  // False at the end. A truncated last record (a crash) ends the file quietly.
  bool next(proto::ReplayRecord& record);
  bool truncated() const { return truncated_; }

 private:
  std::string data_;
  size_t pos_ = 0;
  bool truncated_ = false;
};

}  // namespace pitwall
