// Replay files round-trip, and a crash (a cut-off file) loses only the tail.
#include <doctest/doctest.h>

#include <filesystem>

#include "common/replay.h"
#include "common/textproto.h"

using namespace pitwall;

TEST_CASE("replay records round-trip in order; a truncated tail is dropped quietly") {
  const auto path = (std::filesystem::temp_directory_path() / "pitwall-test.replay").string();
  {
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
  }
  {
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
    CHECK_FALSE(r.truncated());
  }
  // Cut the file in the middle of the last record, as a crash would.
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 3);
  ReplayReader r(path);
  proto::ReplayRecord rec;
  int n = 0;
  while (r.next(rec)) ++n;
  CHECK(n == 300);  // header + 299 states
  CHECK(r.truncated());
}

TEST_CASE("the writer flushes at least once a period, so a crash loses at most that") {
  const auto path = (std::filesystem::temp_directory_path() / "pitwall-flush.replay").string();
  ReplayWriter w(path, 0.0);  // flush on every write
  proto::ReplayRecord r;
  r.mutable_state()->set_tick(1);
  w.write(r);
  // Without closing the writer, the bytes are on disk.
  CHECK(std::filesystem::file_size(path) == r.ByteSizeLong() + 1);
}
