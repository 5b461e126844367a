// The agent watch: whose agent lives, from its control writer's liveliness
// and, on this host, from whether its process runs.
#include <doctest/doctest.h>

#include <unistd.h>

#include <set>

#include "server/agent_watch.h"

using namespace pitwall;
using sim::AgentWatch;

namespace {

dds::Guid guid(uint8_t n) {
  dds::Guid g{};
  g[0] = n;
  return g;
}

const AgentWatch::time_point t0{std::chrono::seconds(100)};

}  // namespace

TEST_CASE("process_running: this process runs, pid 0 and an unused pid do not") {
  CHECK(sim::process_running(static_cast<uint32_t>(getpid())));
  CHECK_FALSE(sim::process_running(0));
  CHECK_FALSE(sim::process_running(4194305));  // above Linux's pid_max limit
}

TEST_CASE("agent watch: live writers, lost liveliness on this host and on another, regained") {
  std::set<uint32_t> running{101, 202};
  AgentWatch w(3, "here", [&](uint32_t pid) { return running.count(pid) > 0; });
  w.joined(0, guid(1), "here", 101);
  w.joined(1, guid(2), "there", 202);
  CHECK_FALSE(w.all_writers_live());  // no control writer seen yet
  w.writer(11, guid(1), true, t0);
  w.writer(22, guid(2), true, t0);
  w.writer(33, guid(9), true, t0);  // a writer of no kart's participant: ignored
  CHECK(w.all_writers_live());      // kart 2 has not joined: not waited for
  CHECK(w.alive() == std::vector<bool>{true, true, true});
  // Both lose their liveliness (stopped, or killed): the local one whose
  // process still runs (stopped) lives; the remote one is gone.
  w.writer(11, std::nullopt, false, t0);  // known handle: no participant needed
  w.writer(22, std::nullopt, false, t0);
  CHECK(w.alive() == std::vector<bool>{true, false, true});
  running.erase(101);  // killed
  CHECK(w.alive() == std::vector<bool>{false, false, true});
  // Regained (its writer asserted itself again).
  w.writer(22, guid(2), true, t0);
  CHECK(w.alive() == std::vector<bool>{false, true, true});
}
