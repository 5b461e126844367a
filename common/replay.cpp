#include "common/replay.h"

#include <google/protobuf/io/coded_stream.h>

#include <stdexcept>

#include "common/textproto.h"

namespace pitwall {

ReplayWriter::ReplayWriter(const std::string& path, double flush_period_s)
    : file_(std::fopen(path.c_str(), "wb"), &std::fclose),
      last_flush_(std::chrono::steady_clock::now()),
      flush_period_(flush_period_s) {
  if (!file_) throw std::runtime_error(path + ": cannot open for writing");
}

ReplayWriter::~ReplayWriter() { flush(); }

void ReplayWriter::write(const proto::ReplayRecord& record) {
  buffer_.clear();
  const size_t size = record.ByteSizeLong();
  uint8_t header[10];
  uint8_t* end = google::protobuf::io::CodedOutputStream::WriteVarint64ToArray(size, header);
  buffer_.append(reinterpret_cast<const char*>(header), static_cast<size_t>(end - header));
  const size_t offset = buffer_.size();
  buffer_.resize(offset + size);
  record.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(buffer_.data() + offset));
  std::fwrite(buffer_.data(), 1, buffer_.size(), file_.get());
  ++records_;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_flush_ >= flush_period_) {
    std::fflush(file_.get());
    last_flush_ = now;
  }
}

void ReplayWriter::flush() {
  if (file_) std::fflush(file_.get());
  last_flush_ = std::chrono::steady_clock::now();
}

ReplayReader::ReplayReader(const std::string& path) {
  try {
    data_ = read_file(path, kMaxDataFileBytes);
  } catch (const TextProtoError& e) {
    throw std::runtime_error(e.what());
  }
}

bool ReplayReader::next(proto::ReplayRecord& record) {
  if (pos_ >= data_.size()) return false;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(data_.data() + pos_),
                                            static_cast<int>(data_.size() - pos_));
  uint64_t size = 0;
  if (!in.ReadVarint64(&size) || size > data_.size() - pos_) {
    truncated_ = true;
    pos_ = data_.size();
    return false;
  }
  const int header = in.CurrentPosition();
  if (static_cast<size_t>(header) + size > data_.size() - pos_ ||
      !record.ParseFromArray(data_.data() + pos_ + static_cast<size_t>(header), static_cast<int>(size))) {
    truncated_ = true;
    pos_ = data_.size();
    return false;
  }
  pos_ += static_cast<size_t>(header) + size;
  return true;
}

}  // namespace pitwall
