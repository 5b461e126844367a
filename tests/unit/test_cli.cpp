// common/cli.h: the options every pitwall program spells the same way.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "common/cli.h"

namespace {

// Parses `args` (without the program name) with --param only; the exit code
// CLI11 would give (0: parsed).
int parse(const std::vector<std::string>& args, pitwall::cli::ControllerParams& params) {
  CLI::App app{"test"};
  pitwall::cli::add_controller_params(app, params);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 parses a reversed vector
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    return e.get_exit_code();
  }
  return 0;
}

}  // namespace

TEST_CASE("--param CONTROLLER:key=value: each into its controller, the last value of a key wins") {
  pitwall::cli::ControllerParams p;
  REQUIRE(parse({"--param", "mcts-rl:min_lane_radius=0", "--param", "e2e:stuck_s=0", "--param",
                 "mcts-rl:min_lane_radius=9", "--param", "mcts-rl:raceline=a=b.raceline"},
                p) == 0);
  CHECK(p.size() == 2);
  CHECK(p["mcts-rl"]["min_lane_radius"] == "9");
  CHECK(p["mcts-rl"]["raceline"] == "a=b.raceline");  // the value runs to the end
  CHECK(p["e2e"]["stuck_s"] == "0");
}

TEST_CASE("--param without a controller, a key or an = is refused and stores nothing") {
  for (const std::string bad : {"mcts-rl", ":k=1", "mcts-rl:=1", "mcts-rl=1", "mcts-rl:k"}) {
    pitwall::cli::ControllerParams p;
    CAPTURE(bad);
    CHECK(parse({"--param", bad}, p) != 0);
    CHECK(p.empty());
  }
}
