// Learned section times (racing_game/section_times.h) against hand-computed
// corrections: a track of 4 checkpoints, rate 0.5.
#include <doctest/doctest.h>

#include <stdexcept>
#include <vector>

#include "agents/racing_game/section_times.h"

using namespace pitwall;
using namespace pitwall::racing;

namespace {

// A plan of waypoints (passage, checkpoint, predicted race time).
struct Point {
  uint32_t passed, checkpoint;
  double time;
};
proto::Plan plan(const std::vector<Point>& points) {
  proto::Plan p;
  for (const Point& q : points) {
    auto* w = p.add_waypoints();
    w->set_passed(q.passed);
    w->set_checkpoint(q.checkpoint);
    w->set_time(q.time);
  }
  return p;
}

// The kart after `passed` passages, each checkpoint's latest passage time.
proto::KartState kart(uint32_t passed, const std::vector<double>& times) {
  proto::KartState k;
  k.set_passed(passed);
  k.set_checkpoint(passed % 4);
  for (double t : times) k.add_checkpoint_times(t);
  return k;
}

}  // namespace

TEST_CASE("section times: a sample moves the section's correction halfway, the next is scored without it") {
  SectionTimes times(4, 0.5);
  // Predicted: section 1 -> 2 takes 1.0 s, section 2 -> 3 takes 1.5 s.
  times.planned(plan({{1, 1, 1.0}, {2, 2, 2.0}, {3, 3, 3.5}}));
  // Achieved 1.2 s and 1.3 s: samples +0.2 and -0.2, corrections +0.1 and -0.1.
  times.observe(kart(3, {0.0, 1.1, 2.3, 3.6}));
  CHECK(times.correction()[1] == doctest::Approx(0.1));
  CHECK(times.correction()[2] == doctest::Approx(-0.1));
  CHECK(times.correction()[0] == 0.0);
  CHECK(times.correction()[3] == 0.0);
  // The next lap's plan carries +0.1 s in section 1 (1.1 s = 1.0 of the
  // equations); achieved 1.2 s again: sample +0.2, correction 0.1 + 0.5 (0.2 - 0.1).
  times.planned(plan({{5, 1, 5.0}, {6, 2, 6.1}}));
  times.observe(kart(6, {4.0, 5.1, 6.3, 3.6}));
  CHECK(times.correction()[1] == doctest::Approx(0.15));
}

TEST_CASE("section times: samples are clipped to half the equations' time, stale and unfinished ones wait or go") {
  SectionTimes times(4, 1.0);
  times.planned(plan({{1, 1, 1.0}, {2, 2, 2.0}, {3, 3, 3.0}}));
  // Section 1 -> 2 took 3 s (a spin): the sample is clipped to +0.5 s.
  // Section 2 -> 3 is not driven yet: its prediction waits.
  times.observe(kart(2, {0.0, 1.0, 4.0, -1.0}));
  CHECK(times.correction()[1] == doctest::Approx(0.5));
  CHECK(times.correction()[2] == 0.0);
  times.observe(kart(3, {0.0, 1.0, 4.0, 4.8}));
  CHECK(times.correction()[2] == doctest::Approx(-0.2));
  // A section whose start was passed more than a lap ago (its time is
  // overwritten): dropped unscored.
  times.planned(plan({{5, 1, 5.0}, {6, 2, 6.0}}));
  times.observe(kart(11, {9.0, 10.0, 7.0, 8.0}));
  CHECK(times.correction()[1] == doctest::Approx(0.5));
}

TEST_CASE("section times: a rate outside 0 to 1 (0 excluded) or a track without checkpoints is refused") {
  CHECK_THROWS_AS(SectionTimes(4, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(SectionTimes(4, 1.5), std::invalid_argument);
  CHECK_THROWS_AS(SectionTimes(0, 0.5), std::invalid_argument);
}
