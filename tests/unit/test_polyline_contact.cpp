// Contacts between closed polylines (the walls' self-crossing check): the
// exact segment test, through vertices too, and the grid search agreeing with
// testing every pair.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "common/polyline_contact.h"

using pitwall::first_contact;
using pitwall::segments_touch;
using Vec = Eigen::Vector2d;
using Lines = std::vector<std::vector<Vec>>;

namespace {

// Whether a segment of p touches one of q; of one line (same), neighbours
// are passed over.
bool segments_of_touch(const std::vector<Vec>& p, const std::vector<Vec>& q, bool same) {
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = same ? i + 1 : 0; j < q.size(); ++j) {
      if (same && (j == i + 1 || (i == 0 && j == p.size() - 1))) continue;  // neighbours
      if (segments_touch(p[i], p[(i + 1) % p.size()], q[j], q[(j + 1) % q.size()])) return true;
    }
  return false;
}

// Every pair of segments, the way the check was written before the grid.
bool any_contact_brute_force(const Lines& lines) {
  for (size_t l = 0; l < lines.size(); ++l)
    for (size_t m = l; m < lines.size(); ++m)
      if (segments_of_touch(lines[l], lines[m], l == m)) return true;
  return false;
}

// A circle of `n` points, radius r around c, its radius jittered by +-jitter.
std::vector<Vec> circle(const Vec& c, double r, int n, double jitter, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<Vec> out;
  for (int k = 0; k < n; ++k) {
    const double a = 2 * std::numbers::pi * k / n;
    const double rr = r + u(rng);
    out.push_back(c + rr * Vec(std::cos(a), std::sin(a)));
  }
  return out;
}

}  // namespace

TEST_CASE("segments_touch: crossings, touches at a vertex, collinear overlaps") {
  CHECK(segments_touch({0, 0}, {2, 2}, {0, 2}, {2, 0}));              // an X
  CHECK(segments_touch({0, 0}, {2, 0}, {1, 0}, {1, 5}));              // a T: an end point on the other segment
  CHECK(segments_touch({0, 0}, {1, 0}, {1, 0}, {2, 3}));              // a shared end point
  CHECK(segments_touch({0, 0}, {3, 0}, {2, 0}, {5, 0}));              // collinear, overlapping
  CHECK_FALSE(segments_touch({0, 0}, {1, 0}, {2, 0}, {3, 0}));        // collinear, apart
  CHECK_FALSE(segments_touch({0, 0}, {1, 0}, {0, 1e-9}, {1, 1e-9}));  // parallel, 1 nm apart
  CHECK_FALSE(segments_touch({0, 0}, {1, 1}, {2, 0}, {1.5, 0.6}));    // would cross beyond an end
}

TEST_CASE("first_contact: a wall crossing another through their vertices is found") {
  // A square and a diamond whose corners sit exactly on the square's vertices.
  const std::vector<Vec> square{{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
  const std::vector<Vec> diamond{{1, -1}, {3, 1}, {1, 3}, {-1, 1}};
  CHECK(first_contact({square, diamond}).has_value());
  // Neighbouring segments of one polyline share a vertex and do not count.
  CHECK_FALSE(first_contact({square}).has_value());
  // A polyline folding back onto itself does.
  const std::vector<Vec> folded{{0, 0}, {2, 0}, {1, 0}, {1, -1}};
  const auto c = first_contact({folded});
  REQUIRE(c.has_value());
  CHECK(c->a.line == 0);
  CHECK(c->b.line == 0);
}

TEST_CASE("first_contact agrees with testing every pair") {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> centre(-30, 30), radius(5, 20);
  int with = 0, without = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Lines lines;
    const int n = 1 + trial % 3;
    for (int l = 0; l < n; ++l)
      lines.push_back(circle({centre(rng), centre(rng)}, radius(rng), 40 + 7 * l, trial % 2 ? 2.0 : 0.0, rng));
    const bool expected = any_contact_brute_force(lines);
    const auto found = first_contact(lines);
    CAPTURE(trial);
    REQUIRE(found.has_value() == expected);
    if (found) {
      const auto &p = lines[found->a.line], &q = lines[found->b.line];
      CHECK(segments_touch(p[found->a.index], p[(found->a.index + 1) % p.size()], q[found->b.index],
                           q[(found->b.index + 1) % q.size()]));
    }
    (expected ? with : without) += 1;
  }
  // Both kinds were tried.
  CHECK(with > 50);
  CHECK(without > 50);
}
