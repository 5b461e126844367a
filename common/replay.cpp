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

void ReplayWriter::append(const proto::ReplayRecord& record) {
  buffer_.clear();
  const size_t size = record.ByteSizeLong();
  uint8_t header[10];
  uint8_t* end = google::protobuf::io::CodedOutputStream::WriteVarint64ToArray(size, header);
  buffer_.append(reinterpret_cast<const char*>(header), static_cast<size_t>(end - header));
  const size_t offset = buffer_.size();
  buffer_.resize(offset + size);
  record.SerializeWithCachedSizesToArray(reinterpret_cast<uint8_t*>(buffer_.data() + offset));
  std::fwrite(buffer_.data(), 1, buffer_.size(), file_.get());
  sha_.update(buffer_);
}

void ReplayWriter::write(const proto::ReplayRecord& record) {
  if (finished_) throw std::logic_error("replay written after its trailer");
  append(record);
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

void ReplayWriter::finish() {
  if (finished_) return;
  proto::ReplayRecord rec;
  rec.mutable_trailer()->set_sha256(sha_.digest());
  rec.mutable_trailer()->set_records(records_);
  append(rec);
  finished_ = true;
  flush();
}

ReplayReader::ReplayReader(const std::string& path) {
  try {
    data_ = read_file(path, kMaxDataFileBytes);
  } catch (const TextProtoError& e) {
    throw std::runtime_error(e.what());
  }
}

ReplayReader ReplayReader::from_bytes(std::string bytes) {
  ReplayReader r;
  r.data_ = std::move(bytes);
  return r;
}

bool ReplayReader::fail(bool truncated, std::string why) {
  truncated_ = truncated;
  corrupt_ = std::move(why);
  pos_ = data_.size();
  return false;
}

void ReplayReader::check_trailer(const proto::ReplayTrailer& trailer) {
  trailer_ = true;
  if (pos_ != data_.size())
    fail(false, "bytes after the trailer");
  else if (trailer.records() != records_)
    fail(false, "the trailer counts " + std::to_string(trailer.records()) + " records, the file holds " +
                    std::to_string(records_));
  else if (trailer.sha256() != sha_.digest())
    fail(false, "digest mismatch: the bytes were changed after they were written");
}

bool ReplayReader::next(proto::ReplayRecord& record) {
  if (pos_ >= data_.size() || damaged() || trailer_) {
    if (!trailer_ && !damaged()) truncated_ = true;
    return false;
  }
  const size_t left = data_.size() - pos_;
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(data_.data() + pos_),
                                            static_cast<int>(std::min<size_t>(left, 10)));
  uint64_t size = 0;
  if (!in.ReadVarint64(&size)) return fail(left < 10, "a record size that is not a varint");
  const size_t header = static_cast<size_t>(in.CurrentPosition());
  if (size > left - header) return fail(true, "");
  const char* body = data_.data() + pos_ + header;
  if (size > static_cast<size_t>(INT32_MAX) || !record.ParseFromArray(body, static_cast<int>(size)))
    return fail(false, "a record that does not parse at byte " + std::to_string(pos_));
  const size_t start = pos_;
  pos_ += header + size;
  if (record.has_trailer()) {
    check_trailer(record.trailer());
    return false;
  }
  sha_.update(std::string_view(data_.data() + start, header + size));
  ++records_;
  return true;
}

std::string ReplayReader::damage() const {
  if (!corrupt_.empty()) return "corrupt replay: " + corrupt_ + " (" + std::to_string(records_) + " records read)";
  if (truncated_)
    return "truncated replay: it ends without its trailer after " + std::to_string(records_) +
           " records (cut short, or written before replays carried a digest)";
  return "";
}

}  // namespace pitwall
