#include <doctest/doctest.h>

#include <thread>

#include "tools/view/sse.h"

using namespace pitwall::view;
using namespace std::chrono_literals;

TEST_CASE("sse_frame: id, event, one data line per line, blank line at the end") {
  CHECK(sse_frame("state", "{\"a\":1}") == "event: state\ndata: {\"a\":1}\n\n");
  CHECK(sse_frame("event", "x", 7) == "id: 7\nevent: event\ndata: x\n\n");
  CHECK(sse_frame("log", "one\ntwo") == "event: log\ndata: one\ndata: two\n\n");
  CHECK(sse_frame("e", "") == "event: e\ndata: \n\n");
}

TEST_CASE("the hub sends the whole log, each kart's latest plan and only the latest state") {
  SseHub hub;
  hub.log("race", "r");
  hub.state("s1");
  hub.state("s2");
  hub.plan(3, "p3a");
  hub.plan(3, "p3b");
  hub.plan(4, "p4");
  hub.log("event", "e");
  SseCursor c;
  const std::string out = hub.next(c, 0ms);
  CHECK(out == sse_frame("race", "r", 0) + sse_frame("event", "e", 1) + sse_frame("plan", "p3b") +
                   sse_frame("plan", "p4") + sse_frame("state", "s2"));
  CHECK(hub.next(c, 0ms).empty());  // nothing new
  hub.plan(4, "p4b");
  CHECK(hub.next(c, 0ms) == sse_frame("plan", "p4b"));
  SseCursor late;  // a page joining late gets the log from the start
  late.log = 1;    // ... or after the last entry it had (reconnect)
  CHECK(hub.next(late, 0ms).find("race") == std::string::npos);
}

TEST_CASE("next waits for news and close ends every wait") {
  SseHub hub;
  SseCursor c;
  std::thread writer([&] {
    std::this_thread::sleep_for(50ms);
    hub.state("s");
  });
  CHECK(hub.next(c, 30s) == sse_frame("state", "s"));
  writer.join();
  std::thread closer([&] {
    std::this_thread::sleep_for(50ms);
    hub.close();
  });
  CHECK(hub.next(c, 30s).empty());
  CHECK(hub.closed());
  closer.join();
}

TEST_CASE("a Watch counts a connected page while it lives") {
  SseHub hub;
  CHECK(hub.watchers() == 0);
  {
    SseHub::Watch a(hub), b(hub);
    CHECK(hub.watchers() == 2);
  }
  CHECK(hub.watchers() == 0);
}
