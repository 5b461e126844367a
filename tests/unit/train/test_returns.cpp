// POCA's lambda-returns, by hand, on a 2-agent, 3-step trajectory where one
// agent finishes early (tools/train/poca/returns.h).
#include <doctest/doctest.h>

#include <stdexcept>

#include "tools/train/poca/returns.h"

using namespace pitwall::train::poca;

TEST_CASE("lambda-returns of one sequence") {
  // gamma 0.9, lambda 0.5: G2 = 3 + 0.9 * 7; G1 = 2 + 0.9 (0.5 * 6 + 0.5 * G2); G0 = 1 + 0.9 (0.5 * 5 + 0.5 * G1)
  const auto g = lambda_returns({1, 2, 3}, {5, 6, 7}, 0.9, 0.5);
  REQUIRE(g.size() == 3);
  CHECK(g[2] == doctest::Approx(9.3));
  CHECK(g[1] == doctest::Approx(2 + 0.9 * (3 + 4.65)));
  CHECK(g[0] == doctest::Approx(1 + 0.9 * (2.5 + 0.5 * g[1])));
  // lambda = 1: discounted sum plus the last bootstrap; lambda = 0: one-step TD targets.
  const auto mc = lambda_returns({1, 1}, {100, 10}, 0.5, 1.0);
  CHECK(mc[0] == doctest::Approx(1 + 0.5 * (1 + 0.5 * 10)));
  const auto td = lambda_returns({1, 1}, {100, 10}, 0.5, 0.0);
  CHECK(td[0] == doctest::Approx(1 + 0.5 * 100));
}

TEST_CASE("group returns: an agent that finishes early bootstraps from the remaining group's value") {
  // Agent A acts at t = 0, 1, 2; agent B at t = 0, 1 and then finishes.
  // Rewards A: 1, 2, 3; B: 4, 5. Group values V0 = 10, V1 = 20, V2 = 30
  // (V2 over A alone). Nobody acts after t = 2: terminal.
  const std::vector<uint8_t> active{1, 1, 1, 1, 1, 0};
  const std::vector<double> reward{1, 4, 2, 5, 3, -99};  // B's t = 2 entry is never read
  const auto r = group_returns(3, 2, active, reward, {10, 20, 30}, 0.9, 0.5);
  REQUIRE(r.size() == 2);
  CHECK(r[0].steps == std::vector<int>{0, 1, 2});
  CHECK(r[1].steps == std::vector<int>{0, 1});
  // A: G2 = 3; G1 = 2 + 0.9 (0.5 * 30 + 0.5 * 3) = 16.85; G0 = 1 + 0.9 (0.5 * 20 + 0.5 * 16.85) = 17.5825
  CHECK(r[0].returns[2] == doctest::Approx(3.0));
  CHECK(r[0].returns[1] == doctest::Approx(16.85));
  CHECK(r[0].returns[0] == doctest::Approx(17.5825));
  // B: G1 = 5 + 0.9 * V2 = 32 (its team's later rewards reach it through V2);
  //    G0 = 4 + 0.9 (0.5 * 20 + 0.5 * 32) = 27.4
  CHECK(r[1].returns[1] == doctest::Approx(32.0));
  CHECK(r[1].returns[0] == doctest::Approx(27.4));
}

TEST_CASE("group returns refuse an agent that comes back after leaving, and mismatched sizes") {
  CHECK_THROWS_AS(group_returns(3, 1, {1, 0, 1}, {1, 1, 1}, {0, 0, 0}, 0.9, 0.5), std::invalid_argument);
  CHECK_THROWS_AS(group_returns(3, 2, {1, 1}, {1, 1}, {0, 0, 0}, 0.9, 0.5), std::invalid_argument);
}
