// The MARL controllers in real races: server and agent processes over DDS,
// the committed policies (policies/*.policy) run with Eigen in the agents.
// What these assert is what the platform owes: the races run to their end
// in lockstep with every control on time, plans reach the replay, the
// policies drive. How well they race is measured by the evaluations in
// docs/training.md, not here.
#include <doctest/doctest.h>

#include "race_harness.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

void check_driven(const proto::Results& r, int karts, uint32_t min_checkpoints) {
  REQUIRE(r.completed());
  REQUIRE(r.karts_size() == karts);
  int finished = 0;
  for (const auto& k : r.karts()) {
    CAPTURE(k.name());
    CHECK(k.late_controls() == 0);
    CHECK(k.checkpoints() >= min_checkpoints);
    finished += k.finished();
  }
  CHECK(finished >= 1);
  CHECK(r.rejected().malformed() + r.rejected().non_finite() + r.rejected().out_of_range() == 0);
}

}  // namespace

TEST_CASE("2v2 on the complex track: mcts-rl against lane followers over DDS") {
  const auto out = out_dir("race-rl-mcts");
  auto config = load_race_config(source("configs/race-2v2-rl.race"));
  config.set_laps(1);
  const auto r = race(write_config(config, out), out, 113);
  INFO(r.error);
  REQUIRE(r.ok);
  check_driven(r.results, 4, 20);
  for (const auto& k : r.results.karts())
    if (k.controller() == "lane-follower") CHECK(k.finished());
  // The planners' plans reached the replay.
  CHECK(std::filesystem::file_size(out + "/race.replay") > 100000);
}

TEST_CASE("2v2 on the complex track: fixed-rl against e2e over DDS") {
  const auto out = out_dir("race-rl-fixed-e2e");
  auto config = load_race_config(source("configs/race-2v2-rl.race"));
  config.set_laps(1);
  config.clear_timing();
  const char* controllers[] = {"fixed-rl", "e2e", "fixed-rl", "e2e"};
  for (int i = 0; i < 4; ++i) {
    auto* k = config.mutable_karts(i);
    k->set_controller(controllers[i]);
    k->clear_params();
  }
  const auto r = race(write_config(config, out), out, 114);
  INFO(r.error);
  REQUIRE(r.ok);
  check_driven(r.results, 4, 5);
}
