// A seeded circuit generator: closed tracks in a length range with a mix of
// hairpins, S-bends, esses, sweepers, corners, kinks and straights, written
// as ordinary track specs (plain segments) that Track::from_proto accepts.
//
// One attempt (all draws from a 64-bit Mersenne twister seeded with the seed,
// so a seed gives one track on every platform):
//   1. a target length T ~ U(min_length, max_length) and a direction (left or
//      right loop, even odds);
//   2. features: one each of hairpin, S-bend, sweeper and kink plus 2 to
//      3 + T / 250 more drawn from all kinds (corners most often), shuffled, a
//      straight after each, a main straight first (the grid); the straights
//      share what the features leave of T;
//   3. the heading closes: the corners and sweepers turning the loop's way
//      are scaled by one factor (0.6 to 1.6, none beyond its kind's limit) so
//      that all angles sum to +-360 (hairpins keep their 150-180 degrees);
//   4. the position closes: of every pair of straights (the main one aside)
//      not within 20 degrees of parallel, the one whose lengths change least
//      while both stay in [10, 250] m takes up the gap;
//   5. everything is scaled to length T (factor 0.75 to 1.35, no centre-line
//      radius below 6.5 m);
//   6. the track must load (Track::from_proto: closure, walls, clearance).
// A failed step starts the next attempt from where the generator's stream is.
#pragma once

#include <cstdint>

#include "proto/track.pb.h"

namespace pitwall {

// Generator seeds from this one up are held out for evaluation
// (pitwall-generalise); training refuses them.
inline constexpr uint64_t kFirstHeldOutSeed = 9001;

struct GeneratorOptions {
  double min_length = 400.0;  // centre-line lap length range, metres
  double max_length = 900.0;
  int max_attempts = 2000;  // before giving up (std::runtime_error)
};

// The track of `seed`, named "gen-<seed>". Throws std::invalid_argument for
// a length range it cannot make (below 250 m, above 5000 m, min > max) and
// std::runtime_error when no attempt succeeded.
proto::Track generate_track(uint64_t seed, const GeneratorOptions& options = {});

}  // namespace pitwall
