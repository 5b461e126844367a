// The seeded circuit generator (common/track_generator.h): 1000 seeds give
// tracks that load, close, keep clearance, stay in the length range and have
// the features asked for; a seed gives one track.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <string>

#include "common/track.h"
#include "common/track_generator.h"

using pitwall::GeneratorOptions;
using pitwall::Track;

namespace {

constexpr double kPi = std::numbers::pi;

// The features of a generated spec: a hairpin (an arc of 150 degrees or
// more), a kink (an arc under the lane rule's bend threshold between two
// straights) and at least one arc each way.
struct Features {
  bool hairpin = false, kink = false, left = false, right = false;
};

Features features_of(const pitwall::proto::Track& spec) {
  Features f;
  const int n = spec.segments_size();
  for (int i = 0; i < n; ++i) {
    if (!spec.segments(i).has_arc()) continue;
    const double a = spec.segments(i).arc().angle_deg();
    f.hairpin |= std::abs(a) >= 150.0;
    f.kink |= std::abs(a) < spec.straight_bend_deg() && spec.segments((i + n - 1) % n).has_straight() &&
              spec.segments((i + 1) % n).has_straight();
    (a > 0 ? f.left : f.right) = true;
  }
  return f;
}

}  // namespace

TEST_CASE("generator: 1000 seeds load, close, keep clearance and stay in the length range") {
  const GeneratorOptions opt;  // 400 to 900 m
  int kinks = 0, hairpins = 0, clockwise = 0;
  std::set<long> lengths;
  for (uint64_t seed = 1; seed <= 1000; ++seed) {
    CAPTURE(seed);
    const pitwall::proto::Track spec = pitwall::generate_track(seed, opt);
    // Loading checks closure within closure_tolerance, the walls and min_clearance.
    const Track t = Track::from_proto(spec);
    CHECK(t.spec().min_clearance() == 2.0);
    CHECK(t.length() >= opt.min_length);
    CHECK(t.length() <= opt.max_length);
    // Closed well within the tolerance (0.05 m): the generator solves exactly.
    const Eigen::Vector2d gap = t.centre(t.length() - 1e-9) - t.centre(0.0);
    CHECK(gap.norm() < 1e-6);
    CHECK(std::abs(std::remainder(t.heading(t.length() - 1e-9) - t.heading(0.0), 2 * kPi)) < 1e-6);
    const Features f = features_of(spec);
    CHECK(f.left);
    CHECK(f.right);  // S-bends and esses turn both ways on every track
    hairpins += f.hairpin ? 1 : 0;
    kinks += f.kink ? 1 : 0;
    double turned = 0.0;
    for (const auto& seg : spec.segments())
      if (seg.has_arc()) turned += seg.arc().angle_deg();
    clockwise += turned < 0 ? 1 : 0;
    lengths.insert(std::lround(t.length()));
  }
  // Every track has its hairpin (one is always drawn) and nearly every one a
  // kink between straights (S-bends may sit next to it instead).
  CHECK(hairpins == 1000);
  CHECK(kinks > 800);
  CHECK(clockwise > 400);
  CHECK(clockwise < 600);
  CHECK(lengths.size() > 400);  // lengths spread over the range
}

TEST_CASE("generator: a seed gives one track, seeds differ") {
  const auto a = pitwall::generate_track(42), b = pitwall::generate_track(42), c = pitwall::generate_track(43);
  CHECK(a.SerializeAsString() == b.SerializeAsString());
  CHECK(a.SerializeAsString() != c.SerializeAsString());
  CHECK(a.name() == "gen-42");
}

TEST_CASE("generator: other length ranges, and ranges it refuses") {
  GeneratorOptions opt;
  opt.min_length = 1500;
  opt.max_length = 2000;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Track t = Track::from_proto(pitwall::generate_track(seed, opt));
    CHECK(t.length() >= 1500);
    CHECK(t.length() <= 2000);
  }
  opt.min_length = 300;
  opt.max_length = 320;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Track t = Track::from_proto(pitwall::generate_track(seed, opt));
    CHECK(t.length() >= 300);
    CHECK(t.length() <= 320);
  }
  opt.min_length = 100;
  CHECK_THROWS_AS(pitwall::generate_track(1, opt), std::invalid_argument);
  opt.min_length = 800;
  opt.max_length = 700;
  CHECK_THROWS_AS(pitwall::generate_track(1, opt), std::invalid_argument);
}
