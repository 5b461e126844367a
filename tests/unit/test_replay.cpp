// Replay files round-trip; a replay ends with a trailer holding the SHA-256
// of what came before, so a cut-off file (a crash, a copy cut short) and a
// changed one (bit flips, an edit) are told from a whole one.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "common/replay.h"
#include "common/textproto.h"
#include "tests/unit/scratch_dir.h"

using namespace pitwall;

namespace {

// A header and 300 states; finished (with its trailer) when `finish`.
std::string write_replay(const std::string& name, bool finish) {
  const auto path = (test::scratch_dir("pitwall-test-replay") / name).string();
  ReplayWriter w(path);
  proto::ReplayRecord h;
  h.mutable_header()->set_format("pitwall-replay-1");
  w.write(h);
  for (int t = 1; t <= 300; ++t) {
    proto::ReplayRecord r;
    r.mutable_state()->set_tick(static_cast<uint64_t>(t));
    r.mutable_state()->add_karts()->set_x(t * 0.5);
    w.write(r);
  }
  CHECK(w.records() == 301);
  if (finish) w.finish();
  return path;
}

// Reads every record; returns how many.
int read_all(ReplayReader& r) {
  proto::ReplayRecord rec;
  int n = 0;
  while (r.next(rec)) ++n;
  return n;
}

}  // namespace

TEST_CASE("replay records round-trip in order, the trailer is checked, not handed on") {
  const auto path = write_replay("pitwall-test.replay", true);
  ReplayReader r(path);
  proto::ReplayRecord rec;
  REQUIRE(r.next(rec));
  CHECK(rec.header().format() == "pitwall-replay-1");
  for (int t = 1; t <= 300; ++t) {
    REQUIRE(r.next(rec));
    CHECK(rec.state().tick() == static_cast<uint64_t>(t));
    CHECK(rec.state().karts(0).x() == t * 0.5);
  }
  CHECK_FALSE(r.next(rec));
  CHECK_FALSE(r.damaged());
  CHECK(r.damage().empty());
}

TEST_CASE("a replay cut short is truncated: in a record, between records, or in half") {
  const auto path = write_replay("pitwall-cut.replay", true);
  const std::string whole = read_file(path, kMaxDataFileBytes);
  for (const size_t keep : {whole.size() - 3, whole.size() - 50, whole.size() / 2, size_t{0}}) {
    auto r = ReplayReader::from_bytes(whole.substr(0, keep));
    // Cut in the trailer (the last 41 bytes), every record is there.
    CHECK(read_all(r) == (keep == whole.size() - 3 ? 301 : keep == whole.size() - 50 ? 300 : keep == 0 ? 0 : 155));
    CHECK(r.truncated());
    CHECK_FALSE(r.corrupt());
    CHECK(r.damage().find("truncated replay") == 0);
  }
  // A writer that never finished (the server crashed) leaves no trailer.
  auto unfinished = ReplayReader(write_replay("pitwall-unfinished.replay", false));
  CHECK(read_all(unfinished) == 301);
  CHECK(unfinished.truncated());
}

TEST_CASE("a replay with a flipped bit, or bytes after its trailer, is corrupt") {
  const std::string whole = read_file(write_replay("pitwall-flip.replay", true), kMaxDataFileBytes);
  for (const size_t at : {whole.size() / 3, whole.size() / 2, whole.size() - 5}) {
    for (const int bit : {0, 3, 7}) {
      std::string bytes = whole;
      bytes[at] = static_cast<char>(bytes[at] ^ (1 << bit));
      auto r = ReplayReader::from_bytes(bytes);
      read_all(r);
      INFO("byte " << at << " bit " << bit << ": " << r.damage());
      CHECK(r.damaged());
    }
  }
  auto extra = ReplayReader::from_bytes(whole + whole.substr(0, 20));
  CHECK(read_all(extra) == 301);
  CHECK(extra.corrupt());
  CHECK(extra.damage().find("bytes after the trailer") != std::string::npos);
}

TEST_CASE("the writer flushes at least once a period, so a crash loses at most that") {
  const auto path = (test::scratch_dir("pitwall-test-replay") / "flush.replay").string();
  ReplayWriter w(path, 0.0);  // flush on every write
  proto::ReplayRecord r;
  r.mutable_state()->set_tick(1);
  w.write(r);
  // Without closing the writer, the bytes are on disk.
  CHECK(std::filesystem::file_size(path) == r.ByteSizeLong() + 1);
}
