// The racing game's named cost terms (agents/lq_game/cost_terms.h): each term
// writes only its own entries, with the values of racing_lq.h, and the game
// built from the whole list is the sum of the games built from each term.
#include <doctest/doctest.h>

#include "agents/lq_game/cost_terms.h"
#include "agents/lq_game/racing_lq.h"

using namespace pitwall::lq_game;

namespace {

Kart kart(double x, double y, double v, int team, double tx, double ty, double tv) {
  Kart k;
  k.x = x;
  k.y = y;
  k.v = v;
  k.team = team;
  k.target_x = tx;
  k.target_y = ty;
  k.target_speed = tv;
  return k;
}

// Two karts of different teams 3 m apart side by side, heading +x; the ego
// (player 0) 1 m/s below its target speed (reference acceleration 3 m/s^2).
std::vector<Kart> pair() { return {kart(0, 0, 10, 1, 5, 0, 11), kart(0, 3, 10, 2, 5, 3, 10)}; }

// The game of pair() built from `terms` alone.
const pitwall::lq::Game& game_of(RacingGame& g, std::vector<CostTerm> terms) {
  g = RacingGame(Options{}, std::move(terms));
  g.solve(pair(), 0);
  return g.game();
}

// Q and l of player 0 at stage t outside the listed (row, col) entries are zero.
int nonzero_entries(const pitwall::lq::Game& game, int t) {
  int n = 0;
  for (Eigen::Index r = 0; r < game.Q(0, t).rows(); ++r) {
    n += game.l(0, t)(r) != 0.0;
    for (Eigen::Index c = 0; c < game.Q(0, t).cols(); ++c) n += game.Q(0, t)(r, c) != 0.0;
  }
  return n;
}

}  // namespace

TEST_CASE("own speed: 2 rho2 on the ego's speed, gradient at the reference's speed") {
  RacingGame g(Options{});
  const auto& game = game_of(g, {{"own speed", add_own_speed}});
  const double rho2 = Options{}.weights.rho2, dt = Options{}.dt;
  for (int t = 1; t <= Options{}.steps; ++t) {
    CHECK(game.Q(0, t)(kV, kV) == doctest::Approx(2 * rho2));
    // Reference speed 10 + 3 t dt against the target 11.
    CHECK(game.l(0, t)(kV) == doctest::Approx(2 * rho2 * (10 + 3 * t * dt - 11)));
    CHECK(nonzero_entries(game, t) == 2);
  }
  CHECK(game.Q(0, 0).isZero());  // no cost at the start state
  CHECK(game.R(0, 0).isZero());  // nor on the inputs
}

TEST_CASE("others' waypoints: an opponent's distance to its waypoint is a reward (-rho5)") {
  RacingGame g(Options{});
  const auto& game = game_of(g, {{"others' waypoints", add_others_waypoints}});
  const double rho5 = Options{}.weights.rho5;
  const int b = 4;  // player 1's block
  CHECK(game.Q(0, 1)(b + kX, b + kX) == doctest::Approx(-2 * rho5));
  CHECK(game.Q(0, 1)(b + kY, b + kY) == doctest::Approx(-2 * rho5));
  // Player 1's reference at t = 1 is 0.2 m along x, its waypoint 5 m ahead.
  CHECK(game.l(0, 1)(b + kX) == doctest::Approx(-2 * rho5 * (10 * 0.02 - 5)));
  CHECK(game.l(0, 1)(b + kY) == doctest::Approx(0.0));
  CHECK(nonzero_entries(game, 1) == 3);
}

TEST_CASE("separation: -w |p_j - p_i|^2 couples the two positions, symmetrically") {
  RacingGame g(Options{});
  const auto& game = game_of(g, {{"separation", add_separation}});
  const Options o;
  // d0 = 3 m > separation_scale = 2 m: w = rho6 (2 / 3)^2.
  const double w = o.weights.rho6 * (2.0 / 3.0) * (2.0 / 3.0);
  const auto& Q = game.Q(0, 1);
  for (int c : {kX, kY}) {
    CHECK(Q(c, c) == doctest::Approx(-2 * w));
    CHECK(Q(4 + c, 4 + c) == doctest::Approx(-2 * w));
    CHECK(Q(c, 4 + c) == doctest::Approx(2 * w));
    CHECK(Q(4 + c, c) == doctest::Approx(2 * w));
  }
  // The references stay 3 m apart in y: the gradient pushes them apart.
  CHECK(game.l(0, 1)(kY) == doctest::Approx(2 * w * 3));
  CHECK(game.l(0, 1)(4 + kY) == doctest::Approx(-2 * w * 3));
}

TEST_CASE("the paper's game is the sum of its terms") {
  RacingGame whole(Options{});
  whole.solve(pair(), 0);
  std::vector<RacingGame> parts;
  for (const CostTerm& term : racing_costs()) {
    parts.emplace_back(Options{}, std::vector<CostTerm>{term});
    parts.back().solve(pair(), 0);
  }
  const auto& game = whole.game();
  for (int i = 0; i < 2; ++i) {
    for (int t = 0; t <= game.horizon(); ++t) {
      Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(8, 8);
      Eigen::VectorXd l = Eigen::VectorXd::Zero(8);
      for (const auto& p : parts) {
        Q += p.game().Q(i, t);
        l += p.game().l(i, t);
      }
      CHECK((game.Q(i, t) - Q).cwiseAbs().maxCoeff() < 1e-12);
      CHECK((game.l(i, t) - l).cwiseAbs().maxCoeff() < 1e-12);
    }
    for (int t = 0; t < game.horizon(); ++t) {
      Eigen::MatrixXd R = Eigen::MatrixXd::Zero(4, 4);
      for (const auto& p : parts) R += p.game().R(i, t);
      CHECK((game.R(i, t) - R).cwiseAbs().maxCoeff() < 1e-15);
    }
  }
  CHECK(racing_costs().size() == 6);
}
