// pitwall-view on a real race: a read-only participant never changes what
// the server does. In lockstep the server awaits only the racing karts'
// controls and the view's state reader is best effort, so a race watched by
// a view gives the replay of a race that nobody watched, byte for byte.
#include <doctest/doctest.h>

#include <chrono>
#include <optional>
#include <thread>

#include "common/textproto.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

const int kDomain = 153;

bool on_time(const LaunchResult& r) {
  for (const auto& k : r.results.karts())
    if (k.late_controls() > 0) return false;
  return true;
}

// One race watched by a view that must see its results and leave.
LaunchResult watched_race(const std::string& config, const std::string& out) {
  // --linger 0: the view exits as soon as it has the results.
  ChildProcess view({bin_dir() + "/pitwall-view", "--config", config, "--domain", std::to_string(kDomain), "--port",
                     "0", "--linger", "0"},
                    out + "/view.log");
  std::this_thread::sleep_for(std::chrono::seconds(1));
  auto r = race(config, out, kDomain);
  std::optional<ExitStatus> status;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!(status = view.poll()) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  REQUIRE(status);  // it saw the results and left
  CHECK(status->ok());
  CHECK(read_file(out + "/view.log").find("results received") != std::string::npos);
  return r;
}

}  // namespace

TEST_CASE("a lockstep race watched by pitwall-view gives the replay of an unwatched one") {
  const auto config = source("configs/race-2v2-oval.race");
  // A race in which a control came too late (a loaded machine) depends on
  // timing and compares with nothing: such a pair is raced again.
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto watched = out_dir("view-watched"), alone = out_dir("view-alone");
    const auto a = watched_race(config, watched);
    const auto b = race(config, alone, kDomain);
    INFO(a.error << b.error);
    REQUIRE(a.ok);
    REQUIRE(b.ok);
    if (!on_time(a) || !on_time(b)) {
      MESSAGE("late controls in attempt " << attempt << ": racing the pair again");
      continue;
    }
    const bool identical = read_file(watched + "/race.replay") == read_file(alone + "/race.replay");
    CHECK(identical);
    return;
  }
  FAIL("every attempt had late controls");
}
