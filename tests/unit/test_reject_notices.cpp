// CONTROL_REJECTED notices: one event per key per interval, each standing
// for every rejection since the previous one.
#include <doctest/doctest.h>

#include "server/reject_notices.h"

using pitwall::proto::Event;
using pitwall::sim::RejectNotices;
using ms = std::chrono::milliseconds;

TEST_CASE("rejection notices: the first is sent, a flood is summed per 100 ms") {
  RejectNotices n(ms(100));
  const RejectNotices::time_point t0{};
  auto e = n.refuse(3, "non-finite control", t0 + ms(1000), 50, 0.1);
  REQUIRE(e.has_value());
  CHECK(e->kind() == Event::CONTROL_REJECTED);
  CHECK(e->kart() == 3);
  CHECK(e->count() == 1);
  CHECK(e->detail() == "non-finite control");
  CHECK(e->tick() == 50);
  // Nine more within 100 ms: held back, none due yet.
  for (int i = 1; i <= 9; ++i) CHECK_FALSE(n.refuse(3, "out of range control", t0 + ms(1000 + 10 * i), 50, 0.1));
  CHECK(n.due(t0 + ms(1099)).empty());
  // Another key is independent.
  CHECK(n.refuse(4, "stale control", t0 + ms(1050), 51, 0.102).has_value());
  // Due once the interval passed: the nine, with the latest reason.
  const auto d = n.due(t0 + ms(1100));
  REQUIRE(d.size() == 1);
  CHECK(d[0].kart() == 3);
  CHECK(d[0].count() == 9);
  CHECK(d[0].detail() == "out of range control");
  CHECK(n.due(t0 + ms(1300)).empty());  // nothing held any more
  // After a quiet interval the next rejection goes out at once.
  e = n.refuse(3, "malformed control", t0 + ms(1300), 60, 0.12);
  REQUIRE(e.has_value());
  CHECK(e->count() == 1);
}

TEST_CASE("rejection notices: drain reports what is held, due or not") {
  RejectNotices n(ms(100));
  const RejectNotices::time_point t0{};
  REQUIRE(n.refuse(1, "a", t0, 0, 0).has_value());
  CHECK_FALSE(n.refuse(1, "b", t0 + ms(1), 0, 0));
  CHECK_FALSE(n.refuse(1, "c", t0 + ms(2), 0, 0));
  const auto d = n.drain();
  REQUIRE(d.size() == 1);
  CHECK(d[0].count() == 2);
  CHECK(d[0].detail() == "c");
  CHECK(n.drain().empty());
}
