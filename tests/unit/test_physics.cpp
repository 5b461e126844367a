// Physics sanity tests with hand-computed expectations (defaults: accel 7, brake 16,
// top 15, reverse 10, coast 5 m/s^2, kart 2 x 0.9 m, 250 kg, grip 2 g .. 0.5 g,
// wear scale 200 rad, min turn radius 2 m), dt = 0.01 s.
#include <doctest/doctest.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <vector>

#include "server/physics.h"

using pitwall::Controls;
using pitwall::sim::KartDynamics;
using pitwall::sim::PhysicsWorld;
using Vec = Eigen::Vector2d;
using Loop = std::vector<Vec>;

namespace {

constexpr double kDt = 0.01;
constexpr double kPi = std::numbers::pi;

pitwall::proto::Physics defaults() { return pitwall::proto::Physics(); }

Loop rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

Loop circle(double r, int n) {
  Loop loop;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    loop.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return loop;
}

// The four corners of a kart's length x width box.
std::vector<Vec> corners(const KartDynamics& d, double length = 2.0, double width = 0.9) {
  const Vec f(std::cos(d.heading), std::sin(d.heading));
  const Vec n(-f.y(), f.x());
  std::vector<Vec> out;
  for (double sl : {-1.0, 1.0})
    for (double sw : {-1.0, 1.0}) out.push_back(d.position + sl * length / 2 * f + sw * width / 2 * n);
  return out;
}

bool bit_equal(double a, double b) { return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b); }

bool bit_equal(const KartDynamics& a, const KartDynamics& b) {
  return bit_equal(a.position.x(), b.position.x()) && bit_equal(a.position.y(), b.position.y()) &&
         bit_equal(a.heading, b.heading) && bit_equal(a.speed, b.speed) &&
         bit_equal(a.lateral_speed, b.lateral_speed) && bit_equal(a.yaw_rate, b.yaw_rate) &&
         bit_equal(a.wear, b.wear) && bit_equal(a.lateral_limit, b.lateral_limit) &&
         bit_equal(a.yaw_integral, b.yaw_integral);
}

bool has_wall_contact(const PhysicsWorld& w, int k) {
  const auto& c = w.wall_contacts();
  return std::find(c.begin(), c.end(), k) != c.end();
}

}  // namespace

TEST_CASE("tyre formulas at hand-computed points") {
  const auto p = defaults();
  // S = 0: factor 4 exp(0) = 4, wear (4 - 4) / 3 = 0; limit 2 g = 19.62.
  CHECK(pitwall::sim::wear_from_yaw_integral(p, 0.0) == doctest::Approx(0.0));
  CHECK(pitwall::sim::lateral_limit(p, 0.0) == doctest::Approx(19.62));
  // wear 0.25: (0.75 * 1.5 + 0.5) g = 1.625 g = 15.94125.
  CHECK(pitwall::sim::lateral_limit(p, 0.25) == doctest::Approx(15.94125));
  // wear 0.5: 1.25 g = 12.2625; wear 1: 0.5 g = 4.905.
  CHECK(pitwall::sim::lateral_limit(p, 0.5) == doctest::Approx(12.2625));
  CHECK(pitwall::sim::lateral_limit(p, 1.0) == doctest::Approx(4.905));
  // wear 0.25 <=> factor 3.25 <=> S = 200 ln(4 / 3.25) = 41.5279.
  CHECK(pitwall::sim::yaw_integral_for_wear(p, 0.25) == doctest::Approx(41.5279).epsilon(1e-5));
  CHECK(pitwall::sim::wear_from_yaw_integral(p, 41.5279) == doctest::Approx(0.25).epsilon(1e-5));
  // S = 200 ln 2: factor 2, wear 2/3. S = 200 ln 1.6 = 94.0007: factor 2.5, wear 0.5.
  CHECK(pitwall::sim::wear_from_yaw_integral(p, 200 * std::log(2.0)) == doctest::Approx(2.0 / 3.0));
  CHECK(pitwall::sim::yaw_integral_for_wear(p, 0.5) == doctest::Approx(94.0007).epsilon(1e-5));
  // Floor: beyond S = 200 ln 4 = 277.26 the factor stays 1, wear 1.
  CHECK(pitwall::sim::wear_from_yaw_integral(p, 277.0) < 1.0);
  CHECK(pitwall::sim::wear_from_yaw_integral(p, 300.0) == doctest::Approx(1.0));
  CHECK(pitwall::sim::wear_from_yaw_integral(p, 1e6) == doctest::Approx(1.0));
  // Inverse round trip and monotonicity.
  double prev_wear = -1, prev_limit = 1e9;
  for (double w = 0.0; w <= 1.0 + 1e-12; w += 0.05) {
    const double s = pitwall::sim::yaw_integral_for_wear(p, w);
    CHECK(pitwall::sim::wear_from_yaw_integral(p, s) == doctest::Approx(w).epsilon(1e-9));
    CHECK(w > prev_wear);
    CHECK(pitwall::sim::lateral_limit(p, w) < prev_limit);
    prev_wear = w;
    prev_limit = pitwall::sim::lateral_limit(p, w);
  }
  // Scale matters: scale 100 halves the S for the same wear.
  auto q = p;
  q.set_wear_yaw_scale(100.0);
  CHECK(pitwall::sim::yaw_integral_for_wear(q, 0.25) == doctest::Approx(41.5279 / 2).epsilon(1e-5));
}

TEST_CASE("a new kart starts at rest with the initial wear") {
  PhysicsWorld w(defaults(), {rect(-10, -5, 100, 5)});
  CHECK(w.add_kart({1, 2}, 0.5, 0.25) == 0);
  CHECK(w.add_kart({5, 2}, 0.0, 0.0) == 1);
  CHECK(w.num_karts() == 2);
  const auto d = w.state(0);
  CHECK(d.position.x() == doctest::Approx(1));
  CHECK(d.position.y() == doctest::Approx(2));
  CHECK(d.heading == doctest::Approx(0.5));
  CHECK(d.speed == 0.0);
  CHECK(d.yaw_rate == 0.0);
  CHECK(d.wear == doctest::Approx(0.25));
  CHECK(d.yaw_integral == doctest::Approx(41.5279).epsilon(1e-5));
  CHECK(d.lateral_limit == doctest::Approx(15.94125));
  CHECK(w.state(1).lateral_limit == doctest::Approx(19.62));
  // Standing still with no command: nothing moves.
  for (int i = 0; i < 100; ++i) w.step(kDt);
  CHECK(w.state(0).position.x() == doctest::Approx(1));
  CHECK(w.state(0).speed == 0.0);
}

TEST_CASE("full throttle reaches top speed after 15/7 = 2.14 s and never exceeds it") {
  PhysicsWorld w(defaults(), {rect(-10, -5, 200, 5)});
  w.add_kart({0, 0}, 0.0, 0.25);
  w.set_command(0, {1.0, 0.0});
  int reached = -1;
  for (int k = 1; k <= 300; ++k) {
    w.step(kDt);
    const auto d = w.state(0);
    REQUIRE(d.speed <= 15.0 + 1e-4);
    // v_k = min(0.07 k, 15)
    CHECK(d.speed == doctest::Approx(std::min(0.07 * k, 15.0)).epsilon(1e-4));
    CHECK(std::abs(d.lateral_speed) < 1e-6);
    CHECK(std::abs(d.heading) < 1e-6);
    if (reached < 0 && d.speed >= 15.0 - 1e-4) reached = k;
  }
  // 15 / 0.07 = 214.3 steps: 15 m/s at step 215 (2.15 s).
  CHECK(reached == 215);
  // x = 0.01 * sum_{k=1}^{214} 0.07 k + 0.01 * 15 * 86 = 16.1035 + 12.9 = 29.0035 m.
  CHECK(w.state(0).position.x() == doctest::Approx(29.0035).epsilon(1e-3));
  // Half throttle accelerates at 3.5 m/s^2: 1 s -> 3.5 m/s.
  PhysicsWorld h(defaults(), {rect(-10, -5, 200, 5)});
  h.add_kart({0, 0}, 0.0, 0.25);
  h.set_command(0, {0.5, 0.0});
  for (int k = 0; k < 100; ++k) h.step(kDt);
  CHECK(h.state(0).speed == doctest::Approx(3.5).epsilon(1e-4));
}

TEST_CASE("braking from 15 m/s stops within 15^2/(2*16) = 7.03 m, then reverse and coast") {
  PhysicsWorld w(defaults(), {rect(-100, -5, 200, 5)});
  w.add_kart({0, 0}, 0.0, 0.25);
  w.set_command(0, {1.0, 0.0});
  for (int k = 0; k < 300; ++k) w.step(kDt);
  REQUIRE(w.state(0).speed == doctest::Approx(15.0));
  const double x0 = w.state(0).position.x();
  w.set_command(0, {-1.0, 0.0});
  int steps = 0;
  while (w.state(0).speed > 0.0 && steps < 1000) {
    w.step(kDt);
    ++steps;
  }
  // Continuous: t = 15/16 = 0.9375 s, d = 7.03 m. Discrete (position integrated with the
  // new velocity): 94 steps, 0.01 * sum_{k=1}^{93} (15 - 0.16 k) = 6.956 m.
  CHECK(steps == 94);
  const double stop = w.state(0).position.x() - x0;
  CHECK(stop == doctest::Approx(6.956).epsilon(2e-3));
  CHECK(stop < 7.03 + 0.05);
  CHECK(stop > 7.03 - 0.15);
  CHECK(w.state(0).speed == doctest::Approx(0.0));
  // Still pressing brake at rest: reverse at 7 m/s^2 up to 10 m/s (10/7 = 1.43 s).
  for (int k = 1; k <= 200; ++k) {
    w.step(kDt);
    REQUIRE(w.state(0).speed >= -10.0 - 1e-4);
    if (k == 100) CHECK(w.state(0).speed == doctest::Approx(-7.0).epsilon(1e-3));
  }
  CHECK(w.state(0).speed == doctest::Approx(-10.0));
  // Coast: -10 m/s decays at 5 m/s^2: -5 after 1 s, 0 after 2 s, never crossing 0.
  w.set_command(0, {0.0, 0.0});
  for (int k = 1; k <= 300; ++k) {
    w.step(kDt);
    REQUIRE(w.state(0).speed <= 1e-6);
    if (k == 100) CHECK(w.state(0).speed == doctest::Approx(-5.0).epsilon(1e-3));
  }
  CHECK(w.state(0).speed == doctest::Approx(0.0));
  // Forward pedal while reversing brakes at 16 m/s^2: -10 -> 0 in 0.625 s, no crossing.
  w.set_command(0, {-1.0, 0.0});
  for (int k = 0; k < 200; ++k) w.step(kDt);
  REQUIRE(w.state(0).speed == doctest::Approx(-10.0));
  w.set_command(0, {1.0, 0.0});
  for (int k = 0; k < 50; ++k) w.step(kDt);
  CHECK(w.state(0).speed == doctest::Approx(-2.0).epsilon(1e-3));
  for (int k = 0; k < 13; ++k) w.step(kDt);  // 0.63 s total: stopped (the 63rd step clamps at 0)
  CHECK(w.state(0).speed == doctest::Approx(0.0));
}

TEST_CASE("steering: curvature steer/2 m at low speed, reversed when reversing") {
  PhysicsWorld w(defaults(), {rect(-300, -300, 300, 300)});
  w.add_kart({0, 0}, 0.0, 0.25);
  w.add_kart({50, 0}, 0.0, 0.25);
  w.set_command(0, {0.3, 1.0});   // forward, full left
  w.set_command(1, {-0.3, 0.5});  // reverse, half left
  for (int k = 0; k < 200; ++k) {
    w.step(kDt);
    const auto a = w.state(0);
    const auto b = w.state(1);
    // Below sqrt(15.94 * 2) = 5.6 m/s the grip does not bind: yaw = v / 2 m (left, > 0).
    if (a.speed > 0.5 && a.speed < 5.0) {
      CHECK(a.yaw_rate == doctest::Approx(a.speed * 0.5).epsilon(1e-2));
      CHECK(a.yaw_rate > 0);
    }
    // Reversing with steer 0.5: curvature 0.25, yaw = v * 0.25 < 0.
    if (b.speed < -0.5 && b.speed > -5.0) {
      CHECK(b.yaw_rate == doctest::Approx(b.speed * 0.25).epsilon(1e-2));
      CHECK(b.yaw_rate < 0);
    }
  }
  // Not moving: no turning.
  PhysicsWorld s(defaults(), {rect(-300, -300, 300, 300)});
  s.add_kart({0, 0}, 0.0, 0.25);
  s.set_command(0, {0.0, 1.0});
  for (int k = 0; k < 100; ++k) s.step(kDt);
  CHECK(s.state(0).heading == 0.0);
}

TEST_CASE("full steer at top speed: lateral acceleration stays within the grip, wear grows") {
  // Open area; the kart circles near the origin (radius 15^2 / 15.94 = 14.1 m), walls 300 m away.
  PhysicsWorld w(defaults(), {rect(-300, -300, 300, 300)});
  w.add_kart({0, -20}, 0.0, 0.25);
  w.set_command(0, {1.0, 0.0});
  for (int k = 0; k < 250; ++k) w.step(kDt);
  REQUIRE(w.state(0).speed == doctest::Approx(15.0));
  w.set_command(0, {1.0, 1.0});  // demanded: v^2 / 2 m = 112.5 m/s^2, far above the grip
  std::vector<Vec> pos{w.state(0).position};
  std::vector<double> limit_before{w.state(0).lateral_limit};
  double s_expected = w.state(0).yaw_integral;
  double prev_wear = w.state(0).wear;
  double prev_limit = w.state(0).lateral_limit;
  double max_ratio = 0.0;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    const double limit = w.state(0).lateral_limit;  // the limit used by this step
    w.step(kDt);
    const auto d = w.state(0);
    // |v * yaw| <= a_lat: 15 * 1.063 = 15.94 at wear 0.25.
    CHECK(std::abs(d.speed * d.yaw_rate) <= limit * 1.001 + 1e-3);
    max_ratio = std::max(max_ratio, std::abs(d.speed * d.yaw_rate) / limit);
    CHECK(d.speed <= 15.0 + 1e-4);
    s_expected += std::abs(d.yaw_rate) * kDt;
    CHECK(d.yaw_integral == doctest::Approx(s_expected).epsilon(1e-9));
    CHECK(d.wear == doctest::Approx(pitwall::sim::wear_from_yaw_integral(w.params(), d.yaw_integral)));
    CHECK(d.lateral_limit == doctest::Approx(pitwall::sim::lateral_limit(w.params(), d.wear)));
    CHECK(d.wear > prev_wear);
    CHECK(d.lateral_limit < prev_limit);
    prev_wear = d.wear;
    prev_limit = d.lateral_limit;
    pos.push_back(d.position);
    limit_before.push_back(limit);
  }
  CHECK(max_ratio > 0.99);  // the grip is what binds
  // 10 s at ~1.06 rad/s turns 10.6 rad > 2 pi: the heading stays wrapped into [-pi, pi] and the
  // motion stays continuous across the wrap; the unwrapped heading change equals the integral
  // of the yaw rate.
  {
    PhysicsWorld v(defaults(), {rect(-300, -300, 300, 300)});
    v.add_kart({0, -20}, 0.0, 0.25);
    v.set_command(0, {1.0, 1.0});
    double unwrapped = 0.0, integral = 0.0;
    KartDynamics prev = v.state(0);
    for (int k = 0; k < 1500; ++k) {
      v.step(kDt);
      const auto d = v.state(0);
      CHECK(std::abs(d.heading) <= kPi + 1e-9);
      CHECK((d.position - prev.position).norm() <= 15.0 * kDt + 1e-4);
      unwrapped += std::remainder(d.heading - prev.heading, 2 * kPi);
      integral += d.yaw_rate * kDt;
      prev = d;
    }
    CHECK(unwrapped > 2.5 * kPi);
    CHECK(unwrapped == doctest::Approx(integral).epsilon(1e-4));
  }
  // Path check: velocities from positions, acceleration over h steps; its component normal to the
  // velocity is the path's lateral acceleration v^2 kappa.
  const int h = 10;
  int binding = 0;
  for (int k = 1; k + h < static_cast<int>(pos.size()); ++k) {
    const Vec u0 = (pos[k] - pos[k - 1]) / kDt;
    const Vec u1 = (pos[k + h] - pos[k + h - 1]) / kDt;
    const Vec acc = (u1 - u0) / (h * kDt);
    const double lat = std::abs(u0.x() * acc.y() - u0.y() * acc.x()) / u0.norm();
    CHECK(lat <= limit_before[k] * 1.01 + 0.05);
    if (k > 50 && lat > 0.95 * limit_before[k + h]) ++binding;
  }
  CHECK(binding > 800);
  // Understeer: the circle radius is v^2 / a_lat = 225 / 15.9 = 14.1 m, not 2 m. Estimate
  // from the positions over the last ~2 s: centre = mean position over whole laps is rough, so
  // use the distance between opposite points of a lap (lap time 2 pi r / v = 5.9 s).
  const double a_lat = w.state(0).lateral_limit;
  const double r_expected = 225.0 / a_lat;
  double r_max = 0;
  for (int k = static_cast<int>(pos.size()) - 600; k < static_cast<int>(pos.size()); ++k)
    r_max = std::max(r_max, (pos[k] - pos.back()).norm() / 2);
  CHECK(r_max == doctest::Approx(r_expected).epsilon(0.03));
  // 10 s at ~1.06 rad/s: S from 41.5 to ~52, wear ~0.30.
  CHECK(w.state(0).yaw_integral == doctest::Approx(41.53 + 10 * 15.94 / 15).epsilon(0.02));
}

TEST_CASE("a kart knocked sideways slides, its lateral speed decaying at the grip limit") {
  // Kart 0 at rest pointing +y; kart 1 T-bones it at ~15 m/s along +x (19 - 0.45 = 18.55 m run,
  // more than the 16.1 m to top speed). Equal masses, restitution 0.1: kart 0 leaves at about
  // (1 + 0.1) / 2 * 15 = 8.25 m/s to its right, and the tyres take away a_lat dt = 15.94 * 0.01
  // = 0.159 m/s per step (not all of it at once): it slides for 8.25 / 15.94 = 0.52 s.
  PhysicsWorld w(defaults(), {rect(-50, -50, 50, 50)});
  w.add_kart({0, 0}, kPi / 2, 0.25);
  w.add_kart({-20, 0}, 0.0, 0.25);
  w.set_command(1, {1.0, 0.0});
  int hit = -1;
  double prev_vl = 0.0;
  int sliding_steps = 0;
  for (int k = 1; k <= 400; ++k) {
    w.step(kDt);
    const auto a = w.state(0);
    if (hit < 0 && !w.kart_contacts().empty()) {
      hit = k;
      w.set_command(1, {-1.0, 0.0});  // kart 1 brakes (16 m/s^2) behind it
      CHECK(w.state(1).speed > 14.0);
    }
    if (hit > 0 && k > hit + 1 && w.kart_contacts().empty() && std::abs(prev_vl) > 0.2) {
      CHECK(a.lateral_speed - prev_vl == doctest::Approx(15.94125 * kDt).epsilon(1e-2));
      ++sliding_steps;
    }
    prev_vl = a.lateral_speed;
  }
  REQUIRE(hit > 0);
  CHECK(sliding_steps > 40);  // ~0.5 s of sliding
  CHECK(sliding_steps < 60);
  CHECK(std::abs(w.state(0).lateral_speed) < 1e-6);
  CHECK(w.state(0).position.x() > 1.5);  // slid about 8.25^2 / (2 * 15.94) = 2.1 m
}

TEST_CASE("fast wear: the limit falls towards 0.5 g and the kart runs ever wider") {
  auto p = defaults();
  p.set_wear_yaw_scale(5.0);  // S for full wear: 5 ln 4 = 6.93 rad
  PhysicsWorld w(p, {rect(-300, -300, 300, 300)});
  w.add_kart({0, -20}, 0.0, 0.0);
  w.set_command(0, {1.0, 0.0});
  for (int k = 0; k < 250; ++k) w.step(kDt);
  w.set_command(0, {1.0, 1.0});
  for (int k = 0; k < 2000; ++k) {
    const double limit = w.state(0).lateral_limit;
    w.step(kDt);
    const auto d = w.state(0);
    CHECK(std::abs(d.speed * d.yaw_rate) <= limit * 1.001 + 1e-3);
  }
  const auto d = w.state(0);
  CHECK(d.wear == doctest::Approx(1.0));
  CHECK(d.lateral_limit == doctest::Approx(4.905));
  // Worn out: yaw = 4.905 / 15 = 0.327 rad/s.
  CHECK(d.yaw_rate == doctest::Approx(4.905 / 15.0).epsilon(1e-2));
}

TEST_CASE("a kart driven into a wall touches it and stays inside") {
  SUBCASE("head-on from rest, wall 19 m ahead of the nose") {
    PhysicsWorld w(defaults(), {rect(-10, -5, 20, 5)});
    w.add_kart({0, 0}, 0.0, 0.25);
    w.set_command(0, {1.0, 0.0});
    int first = -1;
    for (int k = 1; k <= 400; ++k) {
      w.step(kDt);
      const auto d = w.state(0);
      for (const auto& c : corners(d)) REQUIRE(c.x() <= 20.0 + 1e-3);
      if (first < 0 && has_wall_contact(w, 0)) {
        first = k;
        // Nose (x + 1) within the two 1 cm skins of the wall line.
        CHECK(d.position.x() + 1.0 == doctest::Approx(20.0).epsilon(1e-3));
      }
      if (first < 0) CHECK(w.wall_contacts().empty());
    }
    // 19 m from rest: 16.07 m to top speed in 2.14 s, then 2.93 m at 15 m/s: ~2.34 s.
    CHECK(first >= 230);
    CHECK(first <= 240);
    // Pressed against the wall with the throttle on: still touching, at rest.
    CHECK(has_wall_contact(w, 0));
    CHECK(std::abs(w.state(0).speed) < 0.1);
    REQUIRE(w.wall_contacts().size() == 1);
    // Backing away clears the contact.
    w.set_command(0, {-1.0, 0.0});
    for (int k = 0; k < 100; ++k) w.step(kDt);
    CHECK(w.wall_contacts().empty());
  }
  SUBCASE("at 15 m/s, 30 degrees, into a side wall: no tunnelling") {
    PhysicsWorld w(defaults(), {rect(-10, -5, 300, 5)});
    w.add_kart({0, -4}, 0.0, 0.25);
    w.set_command(0, {1.0, 0.0});
    for (int k = 0; k < 250; ++k) w.step(kDt);
    // Turn left hard at top speed until heading ~30 degrees, then straight.
    w.set_command(0, {1.0, 1.0});
    while (w.state(0).heading < kPi / 6) w.step(kDt);
    w.set_command(0, {1.0, 0.0});
    bool touched = false;
    for (int k = 0; k < 500; ++k) {
      w.step(kDt);
      for (const auto& c : corners(w.state(0))) {
        REQUIRE(c.y() <= 5.0 + 1e-3);
        REQUIRE(c.y() >= -5.0 - 1e-3);
      }
      touched = touched || has_wall_contact(w, 0);
    }
    CHECK(touched);
  }
}

TEST_CASE("walls are solid on the drivable side whatever the winding of the loops") {
  // Annulus between r = 40 and r = 50 (a track's two walls), each loop given either way round.
  auto reversed = [](Loop l) {
    std::reverse(l.begin(), l.end());
    return l;
  };
  for (int combo = 0; combo < 4; ++combo) {
    CAPTURE(combo);
    const Loop outer = combo & 1 ? reversed(circle(50, 200)) : circle(50, 200);
    const Loop inner = combo & 2 ? reversed(circle(40, 200)) : circle(40, 200);
    PhysicsWorld w(defaults(), {inner, outer});
    w.add_kart({45, 0}, 0.0, 0.25);   // straight out at the outer wall, 4 m from the nose
    w.add_kart({-45, 0}, 0.0, 0.25);  // straight in at the inner wall
    w.set_command(0, {1.0, 0.0});
    w.set_command(1, {1.0, 0.0});
    bool touched0 = false, touched1 = false;
    for (int k = 0; k < 300; ++k) {
      w.step(kDt);
      for (int i = 0; i < 2; ++i) {
        for (const auto& c : corners(w.state(i))) {
          REQUIRE(c.norm() <= 50.0 + 1e-3);
          REQUIRE(c.norm() >= 40.0 - 1e-2);  // chord sag of the 200-gon: 40 (1 - cos(pi/200)) = 5 mm
        }
      }
      touched0 = touched0 || has_wall_contact(w, 0);
      touched1 = touched1 || has_wall_contact(w, 1);
    }
    CHECK(touched0);
    CHECK(touched1);
    CHECK(w.kart_contacts().empty());
  }
  // An island inside an arena, either way round: hit from outside.
  for (int rev = 0; rev < 2; ++rev) {
    const Loop island = rev ? reversed(rect(10, -5, 20, 5)) : rect(10, -5, 20, 5);
    PhysicsWorld w(defaults(), {rect(-50, -50, 50, 50), island});
    w.add_kart({0, 0}, 0.0, 0.25);
    w.set_command(0, {1.0, 0.0});
    bool touched = false;
    for (int k = 0; k < 300; ++k) {
      w.step(kDt);
      for (const auto& c : corners(w.state(0))) REQUIRE(c.x() <= 10.0 + 1e-3);
      touched = touched || has_wall_contact(w, 0);
    }
    CHECK(touched);
  }
}

TEST_CASE("two karts driven into each other touch, and gaps between boxes") {
  // Far apart: hand-computed distances between the 2 x 0.9 boxes.
  {
    PhysicsWorld w(defaults(), {rect(-50, -50, 50, 50)});
    w.add_kart({0, 0}, 0.0, 0.25);
    w.add_kart({10, 0}, kPi, 0.25);     // nose to nose: 10 - 1 - 1 = 8
    w.add_kart({0, 3}, 0.0, 0.25);      // side by side: 3 - 0.45 - 0.45 = 2.1
    w.add_kart({5, 0}, kPi / 2, 0.25);  // across: 5 - 0.45 - 1 = 3.55
    w.add_kart({10, 5}, 0.0, 0.25);     // corner to corner with kart 0: hypot(8, 4.1) = 8.989
    CHECK(w.gap(0, 1) == doctest::Approx(8.0).epsilon(1e-5));
    CHECK(w.gap(1, 0) == doctest::Approx(8.0).epsilon(1e-5));
    CHECK(w.gap(0, 2) == doctest::Approx(2.1).epsilon(1e-5));
    CHECK(w.gap(0, 3) == doctest::Approx(3.55).epsilon(1e-5));
    CHECK(std::abs(w.gap(0, 4) - 8.9894) < 0.01);  // rounded 1 cm corners add < 7 mm
    CHECK(w.gap(0, 0) == 0.0);
  }
  PhysicsWorld w(defaults(), {rect(-50, -50, 50, 50)});
  w.add_kart({0, 0}, 0.0, 0.25);
  w.add_kart({10, 0}, kPi, 0.25);
  w.set_command(0, {1.0, 0.0});
  w.set_command(1, {1.0, 0.0});
  int first = -1;
  for (int k = 1; k <= 300; ++k) {
    w.step(kDt);
    const double g = w.gap(0, 1);
    CHECK(w.state(0).position.x() < w.state(1).position.x() - 1.8);  // never pass through
    if (first < 0 && !w.kart_contacts().empty()) {
      first = k;
      REQUIRE(w.kart_contacts().size() == 1);
      CHECK(w.kart_contacts()[0] == std::make_pair(0, 1));
      CHECK(g < 0.01);
    }
    if (first < 0) CHECK(g > 0.0);
    if (!w.kart_contacts().empty()) CHECK(g < 0.01);
  }
  // Each closes 4 m from rest at 7 m/s^2: sqrt(2 * 4 / 7) = 1.07 s.
  CHECK(first >= 100);
  CHECK(first <= 112);
  // Pushing against each other with equal throttle: still touching, gap ~ 0.
  CHECK(w.kart_contacts().size() == 1);
  CHECK(w.gap(0, 1) < 0.01);
  CHECK(w.wall_contacts().empty());

  // Head-on at 15 m/s each (closing 0.3 m per step): 44 m apart, each reaches top speed after
  // 16.10 m (214 steps) and they meet after (44 - 2) / 2 = 21 m each: 214 + 4.9 / 0.15 = 247
  // steps. No tunnelling, a contact is reported.
  PhysicsWorld f(defaults(), {rect(-50, -50, 100, 50)});
  f.add_kart({0, 0}, 0.0, 0.25);
  f.add_kart({44, 0}, kPi, 0.25);
  f.set_command(0, {1.0, 0.0});
  f.set_command(1, {1.0, 0.0});
  int hit = -1;
  for (int k = 1; k <= 400; ++k) {
    f.step(kDt);
    REQUIRE(f.state(0).position.x() < f.state(1).position.x() - 1.6);
    if (hit < 0 && !f.kart_contacts().empty()) {
      hit = k;
      CHECK(f.state(0).speed == doctest::Approx(15.0));  // speed of the approach, before the bounce
    }
  }
  CHECK(hit >= 245);
  CHECK(hit <= 249);
}

TEST_CASE("an inactive kart neither moves nor collides, and keeps its last state") {
  auto run = [](bool active, bool* contact) {
    PhysicsWorld w(defaults(), {rect(-10, -5, 100, 5)});
    w.add_kart({0, 0}, 0.0, 0.25);
    w.add_kart({10, 0}, 0.0, 0.25);
    w.set_command(1, {1.0, 0.0});
    for (int k = 0; k < 20; ++k) w.step(kDt);  // kart 1 gets moving: 1.4 m/s
    const auto frozen = w.state(1);
    w.set_active(1, active);
    // Active: kart 1 coasts to a stop and kart 0 runs into it. Inactive: its command is ignored.
    w.set_command(1, {active ? 0.0 : 1.0, 0.0});
    w.set_command(0, {1.0, 0.0});
    *contact = false;
    for (int k = 0; k < 400; ++k) {
      w.step(kDt);
      *contact = *contact || !w.kart_contacts().empty();
    }
    if (!active) {
      CHECK(bit_equal(w.state(1), frozen));
      CHECK(w.state(0).position.x() > 40.0);  // drove straight through: 16.07 + 15 * 1.86 = 44
    }
  };
  bool contact = false;
  run(true, &contact);
  CHECK(contact);  // control: active karts do collide
  run(false, &contact);
  CHECK_FALSE(contact);
}

TEST_CASE("identical worlds with identical commands are bitwise identical after 1000 steps") {
  auto make = [] {
    auto w = std::make_unique<PhysicsWorld>(defaults(), std::vector<Loop>{circle(50, 200), circle(40, 200)});
    for (int i = 0; i < 4; ++i) {
      const double a = 0.15 * i;
      w->add_kart({45 * std::cos(a), 45 * std::sin(a)}, a + kPi / 2, 0.25);
    }
    return w;
  };
  auto a = make();
  auto b = make();
  uint64_t rng = 12345;
  auto next = [&rng] {
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(rng >> 11) / static_cast<double>(1ull << 53) * 2.0 - 1.0;
  };
  int contacts = 0;
  for (int k = 0; k < 1000; ++k) {
    if (k % 10 == 0) {
      for (int i = 0; i < 4; ++i) {
        const Controls c{0.5 + 0.5 * next(), 0.2 + 0.8 * next()};
        a->set_command(i, c);
        b->set_command(i, c);
      }
    }
    a->step(kDt);
    b->step(kDt);
    REQUIRE(a->kart_contacts() == b->kart_contacts());
    REQUIRE(a->wall_contacts() == b->wall_contacts());
    contacts += static_cast<int>(a->kart_contacts().size() + a->wall_contacts().size());
  }
  for (int i = 0; i < 4; ++i) {
    CHECK(bit_equal(a->state(i), b->state(i)));
    CHECK(a->state(i).yaw_integral > 41.6);  // they did drive and turn
  }
  CHECK(contacts > 0);
}

TEST_CASE("timing: step() with 4 karts in two 200-vertex loops (prints, never asserts)") {
  PhysicsWorld w(defaults(), {circle(50, 200), circle(40, 200)});
  for (int i = 0; i < 4; ++i) {
    const double a = 0.3 * i;
    w.add_kart({45 * std::cos(a), 45 * std::sin(a)}, a + kPi / 2, 0.25);
    w.set_command(i, {0.6, 2.0 / 45.0 * (1 + 0.1 * i)});
  }
  for (int k = 0; k < 1000; ++k) w.step(kDt);
  // Best of 10 chunks of 5000 steps (the machine may be shared).
  const int n = 5000;
  double best = 1e9;
  for (int rep = 0; rep < 10; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < n; ++k) w.step(kDt);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("physics step, 4 karts: %.0f steps/s (%.2f us/step)\n", n / best, 1e6 * best / n);
}
