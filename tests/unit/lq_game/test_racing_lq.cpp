// The low-level LQ racing game (agents/lq_game/racing_lq.h): reference
// construction, the single-kart solution against hand calculations, the
// separation term, the game radius, the convexity regularisation, player
// order independence and the mapping to kart controls.
#include <doctest/doctest.h>

#include <cmath>

#include "agents/lq_game/racing_lq.h"

using namespace pitwall::lq_game;

namespace {

Kart kart(double x, double y, double v, double h, int team, double tx, double ty, double tv) {
  Kart k;
  k.x = x;
  k.y = y;
  k.v = v;
  k.heading = h;
  k.team = team;
  k.target_x = tx;
  k.target_y = ty;
  k.target_speed = tv;
  return k;
}

}  // namespace

TEST_CASE("one kart at its target speed follows the pure-pursuit reference exactly") {
  // Kart at the origin heading east at 10 m/s; waypoint (4, 3): distance 5,
  // alpha = atan2(3, 4), sin(alpha) = 0.6, w_ref = v 2 sin(alpha) / 5 = 10 * 1.2 / 5 = 2.4 rad/s.
  // With rho1 = 0 and v = V every linear term is zero, so du = -alpha_0 = 0.
  Options o;
  o.weights.rho1 = 0.0;
  RacingGame game(o);
  const std::vector<Kart> ks{kart(0, 0, 10, 0, 1, 4, 3, 10)};
  const Result r = game.solve(ks, 0);
  CHECK(r.players == 1);
  CHECK(r.ok);
  CHECK(r.regularised == 0);
  CHECK(r.yaw_ref == doctest::Approx(2.4).epsilon(1e-12));
  CHECK(r.yaw_rate == doctest::Approx(2.4).epsilon(1e-12));
  CHECK(std::abs(r.accel) < 1e-12);
}

TEST_CASE("one kart below its target speed: the acceleration solves the 3-step least squares") {
  // v = 8, V = 10, k_v = 3: a_ref = 6; reference speeds rho_v,t = 8 + 6 * 0.02 t,
  // errors e_t = rho_v,t - V = -1.88, -1.76, -1.64 (t = 1, 2, 3). Heading and speed decouple
  // (rho1 = 0: no cost on x, y). The speed deviation dv_t = dt sum_{k<t} da_k, so the
  // first input solves min sum_t rho2 (e_t + (G da)_t)^2 + r_accel |da|^2 with
  // G = dt [1 0 0; 1 1 0; 1 1 1]: (rho2 G'G + r I) da = -rho2 G'e (the feedback
  // solution of a deterministic single-player problem equals the open-loop one).
  Options o;
  o.weights.rho1 = 0.0;
  RacingGame game(o);
  const std::vector<Kart> ks{kart(0, 0, 8, 0, 1, 20, 0, 10)};
  const Result r = game.solve(ks, 0);
  CHECK(r.accel_ref == doctest::Approx(6.0));
  Eigen::Matrix3d G;
  G << 1, 0, 0, 1, 1, 0, 1, 1, 1;
  G *= 0.02;
  const Eigen::Vector3d e(-1.88, -1.76, -1.64);
  const double rho2 = o.weights.rho2, ra = o.weights.r_accel;
  const Eigen::Vector3d da =
      (rho2 * G.transpose() * G + ra * Eigen::Matrix3d::Identity()).ldlt().solve(-rho2 * G.transpose() * e);
  // Unclamped value a_ref + da_0 is above the limit 7 with these weights? Compare the clamp of it.
  CHECK(r.accel == doctest::Approx(std::min(6.0 + da(0), 7.0)).epsilon(1e-9));
  CHECK(da(0) > 0.0);  // behind the target speed: push harder than the reference
  CHECK(std::abs(r.yaw_rate) < 1e-12);
}

TEST_CASE("separation: two karts side by side steer apart, symmetrically, far karts are not in the game") {
  Options o;
  o.weights.rho1 = 0.0;
  RacingGame game(o);
  // Ego at (0, 0), the other 1.5 m to its left; both east at 10 m/s, waypoints straight ahead.
  std::vector<Kart> ks{kart(0, 0, 10, 0, 1, 10, 0, 10), kart(0, 1.5, 10, 0, 2, 10, 1.5, 10)};
  const Result r0 = game.solve(ks, 0);
  CHECK(r0.players == 2);
  CHECK(r0.yaw_rate < 0.0);  // away from the kart on its left: turn right
  const Result r1 = game.solve(ks, 1);
  CHECK(r1.yaw_rate > 0.0);
  CHECK(r1.yaw_rate == doctest::Approx(-r0.yaw_rate).epsilon(1e-9));
  // No separation weight: no reason to steer.
  Options o0 = o;
  o0.weights.rho6 = 0.0;
  o0.weights.rho5 = 0.0;
  RacingGame g0(o0);
  CHECK(std::abs(g0.solve(ks, 0).yaw_rate) < 1e-12);
  // 9 m away: outside the 8 m radius, a one-player game again.
  ks[1].y = 9.0;
  ks[1].target_y = 9.0;
  const Result far = game.solve(ks, 0);
  CHECK(far.players == 1);
  CHECK(std::abs(far.yaw_rate) < 1e-12);
  // Retired karts are not in the game.
  ks[1].y = 1.5;
  ks[1].target_y = 1.5;
  ks[1].active = false;
  CHECK(game.solve(ks, 0).players == 1);
}

TEST_CASE("player order: the ego's answer does not depend on the order of the karts") {
  Options o;
  RacingGame game(o);
  const Kart a = kart(0, 0, 9, 0.1, 1, 6, 1, 12);
  const Kart b = kart(2, 1.2, 11, -0.05, 1, 8, 0.5, 13);     // teammate
  const Kart c = kart(-1.5, -1.5, 10, 0.2, 2, 5, -0.5, 11);  // opponent
  const Kart d = kart(3, -2, 8, 0.0, 2, 9, -2, 10);          // opponent
  const Result r1 = game.solve({a, b, c, d}, 0);
  const Result r2 = game.solve({d, c, b, a}, 3);
  const Result r3 = game.solve({c, a, d, b}, 1);
  CHECK(r1.players == 4);
  CHECK(r2.accel == doctest::Approx(r1.accel).epsilon(1e-12));
  CHECK(r2.yaw_rate == doctest::Approx(r1.yaw_rate).epsilon(1e-12));
  CHECK(r3.accel == doctest::Approx(r1.accel).epsilon(1e-12));
  CHECK(r3.yaw_rate == doctest::Approx(r1.yaw_rate).epsilon(1e-12));
  // Team matters: making b an opponent changes the ego's answer.
  Kart b2 = b;
  b2.team = 2;
  const Result r4 = game.solve({a, b2, c, d}, 0);
  CHECK(r4.yaw_rate != doctest::Approx(r1.yaw_rate).epsilon(1e-9));
}

TEST_CASE("a strongly concave separation is regularised, counted, and stays finite") {
  Options o;
  o.weights.rho6 = 1e5;  // far beyond the input cost: the own problems are concave
  o.weights.r_accel = 1e-4;
  o.weights.r_yaw = 1e-4;
  RacingGame game(o);
  const std::vector<Kart> ks{kart(0, 0, 10, 0, 1, 10, 0, 10), kart(0.5, 1.0, 10, 0, 2, 10, 1, 10)};
  const Result r = game.solve(ks, 0);
  CHECK(r.regularised > 0);
  CHECK(game.total_regularisations() == r.regularised);
  CHECK(std::isfinite(r.accel));
  CHECK(std::isfinite(r.yaw_rate));
  CHECK(r.accel <= 7.0);
  CHECK(r.accel >= -16.0);
  // The default weights are convex for the same karts.
  RacingGame normal{Options{}};
  CHECK(normal.solve(ks, 0).regularised == 0);
}

TEST_CASE("controls: throttle, brake and steer mapping") {
  const Options o;
  // a = 3.5 -> 3.5 / 7 = 0.5; a = -8 -> -8 / 16 = -0.5.
  CHECK(to_command(3.5, 0, 10, o).throttle == doctest::Approx(0.5));
  CHECK(to_command(-8, 0, 10, o).throttle == doctest::Approx(-0.5));
  // Outside the coasting dead band: a = 0.007 -> 0.001 -> 0.01.
  CHECK(to_command(0.007, 0, 10, o).throttle == doctest::Approx(0.01));
  CHECK(to_command(0.0, 0, 10, o).throttle == 0.0);
  CHECK(to_command(20, 0, 10, o).throttle == 1.0);
  // steer = w r_min / max(v, 1): 2.4 * 2 / 10 = 0.48; at 0.5 m/s: 0.3 * 2 / 1 = 0.6.
  CHECK(to_command(0, 2.4, 10, o).steer == doctest::Approx(0.48));
  CHECK(to_command(0, 0.3, 0.5, o).steer == doctest::Approx(0.6));
  CHECK(to_command(0, -9, 10, o).steer == -1.0);
}
