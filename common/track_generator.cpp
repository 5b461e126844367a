// The seeded circuit generator (see track_generator.h).
#include "common/track_generator.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/track.h"

namespace pitwall {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMinStraight = 10.0, kMaxStraight = 250.0;
constexpr double kMinRadius = 6.5;  // centre line: 1.5 m inside a 10 m wide track's tightest corner

// Uniform draws from the twister's raw output (std::uniform_*_distribution
// differ between standard libraries).
class Rng {
 public:
  explicit Rng(uint64_t seed) : gen_(seed) {}
  double uniform(double a, double b) { return a + (b - a) * static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  int integer(int a, int b) { return a + static_cast<int>(gen_() % static_cast<uint64_t>(b - a + 1)); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

 private:
  std::mt19937_64 gen_;
};

// One piece of the layout being made.
struct Piece {
  bool straight = true;
  double length = 0.0;     // straights
  double radius = 0.0;     // arcs: centre-line radius
  double angle = 0.0;      // arcs: degrees, signed
  double max_angle = 0.0;  // > 0: a corner of the loop's way, scaled to close the heading, up to this
};

Piece straight(double length) { return Piece{true, length, 0, 0, 0}; }
Piece arc(double radius, double angle, double max_angle = 0.0) { return Piece{false, 0, radius, angle, max_angle}; }

enum class Kind { Hairpin, SBend, Esses, Sweeper, Corner, Kink };

// The arcs of one feature; `way` is +1 for a left loop, -1 for a right one.
void add_feature(Kind kind, int way, Rng& rng, std::vector<Piece>& out) {
  const int side = rng.chance(0.5) ? 1 : -1;
  switch (kind) {
    case Kind::Hairpin:
      out.push_back(arc(rng.uniform(8.5, 11.0), way * rng.uniform(150.0, 180.0)));
      break;
    case Kind::SBend: {
      const double a = rng.uniform(30.0, 70.0);
      out.push_back(arc(rng.uniform(10.0, 18.0), side * a));
      if (rng.chance(0.5)) out.push_back(straight(rng.uniform(4.0, 10.0)));
      out.push_back(arc(rng.uniform(10.0, 18.0), -side * a));
      break;
    }
    case Kind::Esses: {
      const double x = rng.uniform(25.0, 50.0), y = rng.uniform(25.0, 50.0), r = rng.uniform(10.0, 16.0);
      out.push_back(arc(r, side * x));
      out.push_back(arc(r, -side * (x + y)));
      out.push_back(arc(r, side * y));
      break;
    }
    case Kind::Sweeper:
      out.push_back(arc(rng.uniform(25.0, 45.0), way * rng.uniform(60.0, 120.0), 140.0));
      break;
    case Kind::Corner:
      if (rng.chance(0.3))
        out.push_back(arc(rng.uniform(9.0, 20.0), -way * rng.uniform(40.0, 90.0)));
      else
        out.push_back(arc(rng.uniform(8.0, 20.0), way * rng.uniform(45.0, 110.0), 135.0));
      break;
    case Kind::Kink:
      out.push_back(arc(rng.uniform(30.0, 60.0), side * rng.uniform(8.0, 22.0)));
      break;
  }
}

double arc_length(const Piece& p) { return p.radius * std::abs(p.angle) * kDeg; }

// Steps 1-2: the features with straights sized for about `target` metres.
std::vector<Piece> draft(int way, double target, Rng& rng) {
  std::vector<Kind> kinds{Kind::Hairpin, Kind::SBend, Kind::Sweeper, Kind::Kink};
  const Kind pool[] = {Kind::Corner, Kind::Corner,  Kind::Corner, Kind::Hairpin, Kind::SBend,
                       Kind::Esses,  Kind::Sweeper, Kind::Kink,   Kind::Corner};
  const int extra = rng.integer(2, 3 + static_cast<int>(target / 250.0));
  for (int k = 0; k < extra; ++k) kinds.push_back(pool[rng.integer(0, 8)]);
  for (size_t k = kinds.size() - 1; k > 0; --k)
    std::swap(kinds[k], kinds[static_cast<size_t>(rng.integer(0, static_cast<int>(k)))]);
  std::vector<Piece> out{straight(0.0)};  // the main straight (the grid)
  std::vector<size_t> slots{0};
  std::vector<double> weight{rng.uniform(3.0, 6.0)};
  double fixed = 0.0;  // arcs and the straights inside features
  for (Kind kind : kinds) {
    const size_t first = out.size();
    add_feature(kind, way, rng, out);
    for (size_t i = first; i < out.size(); ++i) fixed += out[i].straight ? out[i].length : arc_length(out[i]);
    slots.push_back(out.size());
    weight.push_back(rng.uniform(0.5, 3.0));
    out.push_back(straight(0.0));
  }
  double total_w = 0.0;
  for (double w : weight) total_w += w;
  const double budget = std::max(0.0, target - fixed);
  for (size_t k = 0; k < slots.size(); ++k) out[slots[k]].length = std::max(kMinStraight, budget * weight[k] / total_w);
  return out;
}

// Step 3: scales the loop-way corners so that all angles sum to 360 * way.
bool close_heading(int way, std::vector<Piece>& pieces) {
  double scaled = 0.0, rest = 0.0;
  for (const Piece& p : pieces)
    if (!p.straight) (p.max_angle > 0 ? scaled : rest) += p.angle;
  if (scaled == 0.0) return false;
  const double f = (360.0 * way - rest) / scaled;
  if (f < 0.6 || f > 1.6) return false;
  for (Piece& p : pieces)
    if (p.max_angle > 0) {
      p.angle *= f;
      if (std::abs(p.angle) > p.max_angle) return false;
    }
  return true;
}

// Where the chain of pieces ends, and the direction of each straight.
Eigen::Vector2d walk(const std::vector<Piece>& pieces, std::vector<Eigen::Vector2d>& dirs) {
  Eigen::Vector2d p(0, 0);
  double h = 0.0;
  dirs.assign(pieces.size(), Eigen::Vector2d::Zero());
  for (size_t i = 0; i < pieces.size(); ++i) {
    const Piece& pc = pieces[i];
    const Eigen::Vector2d d(std::cos(h), std::sin(h)), left(-std::sin(h), std::cos(h));
    if (pc.straight) {
      dirs[i] = d;
      p += pc.length * d;
      continue;
    }
    const double k = (pc.angle > 0 ? 1.0 : -1.0) / pc.radius;
    const Eigen::Vector2d centre = p + left / k;
    h += pc.angle * kDeg;
    p = centre - Eigen::Vector2d(-std::sin(h), std::cos(h)) / k;
  }
  return p;
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Step 4: two straights take up the gap, the pair changed least.
bool close_position(std::vector<Piece>& pieces) {
  std::vector<Eigen::Vector2d> dirs;
  const Eigen::Vector2d g = -walk(pieces, dirs);
  double best = HUGE_VAL;
  size_t bi = 0, bj = 0;
  double bdi = 0, bdj = 0;
  for (size_t i = 1; i < pieces.size(); ++i)
    for (size_t j = i + 1; j < pieces.size(); ++j) {
      if (!pieces[i].straight || !pieces[j].straight) continue;
      const double det = cross(dirs[i], dirs[j]);
      if (std::abs(det) < std::sin(20.0 * kDeg)) continue;
      const double di = cross(g, dirs[j]) / det, dj = cross(dirs[i], g) / det;
      const double li = pieces[i].length + di, lj = pieces[j].length + dj;
      if (li < kMinStraight || lj < kMinStraight || li > kMaxStraight || lj > kMaxStraight) continue;
      if (std::abs(di) + std::abs(dj) < best) best = std::abs(di) + std::abs(dj), bi = i, bj = j, bdi = di, bdj = dj;
    }
  if (best == HUGE_VAL) return false;
  pieces[bi].length += bdi;
  pieces[bj].length += bdj;
  return true;
}

// Step 5: the whole layout scaled to `target` metres.
bool scale_to(double target, std::vector<Piece>& pieces) {
  double length = 0.0;
  for (const Piece& p : pieces) length += p.straight ? p.length : arc_length(p);
  const double f = target / length;
  if (f < 0.75 || f > 1.35) return false;
  for (Piece& p : pieces) {
    p.length *= f;
    p.radius *= f;
    if (!p.straight && p.radius < kMinRadius) return false;
  }
  return true;
}

proto::Track to_spec(uint64_t seed, const std::vector<Piece>& pieces) {
  proto::Track t;
  t.set_name("gen-" + std::to_string(seed));
  for (const Piece& p : pieces) {
    proto::Segment* s = t.add_segments();
    if (p.straight) {
      s->mutable_straight()->set_length(p.length);
    } else {
      s->mutable_arc()->set_radius(p.radius);
      s->mutable_arc()->set_angle_deg(p.angle);
    }
  }
  return t;
}

std::optional<proto::Track> attempt(uint64_t seed, const GeneratorOptions& o, Rng& rng) {
  const double target = rng.uniform(o.min_length, o.max_length);
  const int way = rng.chance(0.5) ? 1 : -1;
  std::vector<Piece> pieces = draft(way, target, rng);
  if (!close_heading(way, pieces) || !close_position(pieces) || !scale_to(target, pieces)) return std::nullopt;
  proto::Track spec = to_spec(seed, pieces);
  try {
    const Track track = Track::from_proto(spec);
    if (track.length() < o.min_length || track.length() > o.max_length) return std::nullopt;
    return track.spec();
  } catch (const TrackError&) {
    return std::nullopt;
  }
}

}  // namespace

proto::Track generate_track(uint64_t seed, const GeneratorOptions& options) {
  if (!(options.min_length >= 250.0) || !(options.max_length <= 5000.0) || options.min_length > options.max_length)
    throw std::invalid_argument("track generator: length range " + std::to_string(options.min_length) + ":" +
                                std::to_string(options.max_length) + " m must lie within 250:5000 m, min <= max");
  Rng rng(seed);
  for (int a = 0; a < options.max_attempts; ++a)
    if (auto spec = attempt(seed, options, rng)) return *spec;
  throw std::runtime_error("track generator: seed " + std::to_string(seed) + " gave no valid track in " +
                           std::to_string(options.max_attempts) + " attempts");
}

}  // namespace pitwall
