// Authoring forms of a track resolved into plain segments (see track_author.h).
#include "common/track_author.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "common/track.h"

namespace pitwall {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
// Shortest straight the loader accepts (Straight.length's range).
constexpr double kMinStraight = 0.01;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

[[noreturn]] void fail(const std::string& msg) { throw TrackError(msg); }

Eigen::Vector2d dir(double h) { return {std::cos(h), std::sin(h)}; }
Eigen::Vector2d left_of(double h) { return {-std::sin(h), std::cos(h)}; }

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

std::string seg_name(int i) { return "segments[" + std::to_string(i) + "]"; }

// The corners' angles must sum to +-360 degrees for the heading to close.
void check_turning(const proto::Track& spec) {
  double sum = 0.0;
  for (const proto::Segment& seg : spec.segments())
    if (seg.has_arc()) sum += seg.arc().angle_deg();
  const double off = std::abs(std::abs(sum) - 360.0);
  if (off > 1e-6 * 180.0 / kPi)
    fail("segments: centre line does not close: the corners turn " + fmt(sum) +
         " deg in all, a closed track turns +360 or -360 (" + fmt(off) + " deg off): change the corners' angle_deg");
}

struct Chain {
  Eigen::Vector2d end{0, 0};                // where the centre line ends
  std::vector<int> solved;                  // indices of the solved straights
  std::vector<Eigen::Vector2d> directions;  // their directions
};

// The centre line walked with the solved straights at length 0.
Chain walk(const proto::Track& spec) {
  Chain c;
  Eigen::Vector2d p(spec.start_x(), spec.start_y());
  double h = spec.start_heading_deg() * kDeg;
  for (int i = 0; i < spec.segments_size(); ++i) {
    const proto::Segment& seg = spec.segments(i);
    if (seg.has_straight()) {
      if (seg.straight().solve()) {
        c.solved.push_back(i);
        c.directions.push_back(dir(h));
      } else {
        p += seg.straight().length() * dir(h);
      }
      continue;
    }
    const double k = (seg.arc().angle_deg() > 0 ? 1.0 : -1.0) / seg.arc().radius();
    const Eigen::Vector2d centre = p + left_of(h) / k;
    h += seg.arc().angle_deg() * kDeg;
    p = centre - left_of(h) / k;
  }
  c.end = p;
  return c;
}

// Lengths of the solved straights that close the chain (see the header).
std::vector<double> solve_lengths(const proto::Track& spec, const Chain& c) {
  const Eigen::Vector2d g = Eigen::Vector2d(spec.start_x(), spec.start_y()) - c.end;
  std::vector<double> len;
  if (c.solved.size() == 1) {
    const Eigen::Vector2d& d = c.directions[0];
    const double across = std::abs(cross(d, g));
    if (across > spec.closure_tolerance())
      fail(seg_name(c.solved[0]) + ".straight.solve: one straight cannot close this loop: the gap is " + fmt(across) +
           " m across its direction; mark a second straight, not parallel to it, solve: true");
    len.push_back(g.dot(d));
  } else {
    const Eigen::Vector2d &d1 = c.directions[0], &d2 = c.directions[1];
    const double det = cross(d1, d2);
    if (std::abs(det) < std::sin(5.0 * kDeg))
      fail(seg_name(c.solved[0]) + " and " + seg_name(c.solved[1]) +
           ": the two solved straights are (nearly) parallel; solve two that are not");
    len.push_back(cross(g, d2) / det);
    len.push_back(cross(d1, g) / det);
  }
  for (size_t k = 0; k < len.size(); ++k)
    if (len[k] < kMinStraight)
      fail(seg_name(c.solved[k]) + ".straight.solve: the loop closes only with a length of " + fmt(len[k]) +
           " m here: lengthen or shorten the other pieces, or solve another straight");
  return len;
}

proto::Track close_segments(const proto::Track& spec) {
  check_turning(spec);
  const Chain c = walk(spec);
  if (c.solved.empty()) return spec;
  if (c.solved.size() > 2)
    fail(seg_name(c.solved[2]) + ".straight.solve: at most two straights may be solved (" +
         std::to_string(c.solved.size()) + " are)");
  const std::vector<double> len = solve_lengths(spec, c);
  proto::Track closed = spec;
  for (size_t k = 0; k < len.size(); ++k) {
    proto::Straight* st = closed.mutable_segments(c.solved[k])->mutable_straight();
    st->clear_solve();
    st->set_length(len[k]);
  }
  return closed;
}

// ---------------------------------------------------------------------------
// Centre points

struct Corner {
  Eigen::Vector2d p{0, 0};
  double turn = 0.0;     // signed, radians, positive left
  double radius = 0.0;   // centre-line radius of the arc
  double tangent = 0.0;  // distance from p to where the arc touches each edge
  proto::LaneRule lane_rule = proto::LANE_RULE_AUTO;
};

std::vector<Corner> corners_of(const proto::Track& spec) {
  const int n = spec.centre_points_size();
  if (n < 3) fail("centre_points: at least 3 points are needed, " + std::to_string(n) + " given");
  std::vector<Corner> cs(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const proto::CentrePoint& q = spec.centre_points(k);
    const std::string f = "centre_points[" + std::to_string(k) + "]";
    if (!q.has_x() || !q.has_y()) fail(f + ": x and y are required");
    if (!std::isfinite(q.x()) || !std::isfinite(q.y())) fail(f + ": x and y must be finite");
    cs[static_cast<size_t>(k)].p = {q.x(), q.y()};
    const double r = q.has_radius() ? q.radius() : spec.corner_radius();
    if (!std::isfinite(r) || r <= spec.width() / 2.0)
      fail(f + ".radius: " + fmt(r) + " must exceed half the track width (" + fmt(spec.width() / 2.0) + ")");
    cs[static_cast<size_t>(k)].radius = r;
    cs[static_cast<size_t>(k)].lane_rule = q.lane_rule();
  }
  for (int k = 0; k < n; ++k) {
    Corner& c = cs[static_cast<size_t>(k)];
    const Eigen::Vector2d in = c.p - cs[static_cast<size_t>((k + n - 1) % n)].p;
    const Eigen::Vector2d out = cs[static_cast<size_t>((k + 1) % n)].p - c.p;
    const std::string f = "centre_points[" + std::to_string(k) + "]";
    if (in.norm() < kMinStraight || out.norm() < kMinStraight) fail(f + ": repeats a neighbouring point");
    c.turn = std::atan2(cross(in, out), in.dot(out));
    if (std::abs(c.turn) > 179.0 * kDeg)
      fail(f + ": the line turns back on itself there (" + fmt(c.turn / kDeg) + " deg)");
    c.tangent = c.radius * std::tan(std::abs(c.turn) / 2.0);
  }
  return cs;
}

// Straight from corner k to corner k + 1, then the arc of corner k + 1.
void add_edge(const std::vector<Corner>& cs, size_t k, proto::Track& out) {
  const size_t n = cs.size();
  const Corner &a = cs[k], &b = cs[(k + 1) % n];
  const double edge = (b.p - a.p).norm();
  const double len = edge - a.tangent - b.tangent;
  if (len < -1e-9)
    fail("centre_points[" + std::to_string(k) + "] to [" + std::to_string((k + 1) % n) + "]: their corners need " +
         fmt(a.tangent + b.tangent) + " m of the " + fmt(edge) +
         " m between the points: smaller radii, or the points farther apart");
  if (len >= kMinStraight) out.add_segments()->mutable_straight()->set_length(len);
  if (b.turn != 0.0) {
    proto::Arc* arc = out.add_segments()->mutable_arc();
    arc->set_radius(b.radius);
    arc->set_angle_deg(b.turn / kDeg);
    if (b.lane_rule != proto::LANE_RULE_AUTO) arc->set_lane_rule(b.lane_rule);
  }
}

proto::Track close_points(const proto::Track& spec) {
  if (spec.segments_size() > 0) fail("centre_points: give either segments or centre_points, not both");
  if (spec.has_start_x() || spec.has_start_y() || spec.has_start_heading_deg())
    fail("centre_points: the start comes from the points; leave out start_x, start_y and start_heading_deg");
  const std::vector<Corner> cs = corners_of(spec);
  proto::Track out = spec;
  out.clear_centre_points();
  out.clear_corner_radius();
  const Eigen::Vector2d u = (cs[1].p - cs[0].p).normalized();
  const Eigen::Vector2d start = cs[0].p + cs[0].tangent * u;
  out.set_start_x(start.x());
  out.set_start_y(start.y());
  out.set_start_heading_deg(std::atan2(u.y(), u.x()) / kDeg);
  for (size_t k = 0; k < cs.size(); ++k) add_edge(cs, k, out);
  check_turning(out);
  return out;
}

}  // namespace

proto::Track close_track(const proto::Track& spec) {
  return spec.centre_points_size() > 0 ? close_points(spec) : close_segments(spec);
}

namespace {

// +1 for an arc turning left, -1 right, 0 for a straight; i wraps round.
int turn_sign(const proto::Track& closed, int i) {
  const int n = closed.segments_size();
  const proto::Segment& s = closed.segments((i % n + n) % n);
  return s.has_arc() ? (s.arc().angle_deg() > 0 ? 1 : -1) : 0;
}

// The bend of arc i: with the arcs either side turning the same way (degrees).
double run_bend(const proto::Track& closed, int i) {
  const int n = closed.segments_size(), sg = turn_sign(closed, i);
  double bend = std::abs(closed.segments(i).arc().angle_deg());
  int back = 1, fwd = 1;
  for (; back < n && turn_sign(closed, i - back) == sg; ++back)
    bend += std::abs(closed.segments(((i - back) % n + n) % n).arc().angle_deg());
  for (; fwd < n - back + 1 && turn_sign(closed, i + fwd) == sg; ++fwd)
    bend += std::abs(closed.segments((i + fwd) % n).arc().angle_deg());
  return bend;
}

// Length of [a, a + la) inside [x, x + w) on a loop of length `loop` (w <= loop).
double overlap_on_loop(double a, double la, double x, double w, double loop) {
  double o = 0.0;
  for (double shift : {-loop, 0.0, loop}) o += std::max(0.0, std::min(a + shift + la, x + w) - std::max(a + shift, x));
  return o;
}

// Marks in `curve` the gentle arcs (`gentle[i]`) that turn straight_bend_deg
// the same way, net, within bend_window metres of centre line together, on
// a stretch without a corner of its own (an arc that is not gentle): a curve
// drawn as a polygon of many points. Beside a corner the run rule alone
// decides, as it did before bend_window. The windows tried start or end at
// every piece boundary (the net turning is piecewise linear in the window's
// start, so its extremes are there).
void mark_window_bends(const proto::Track& closed, const std::vector<bool>& gentle, std::vector<bool>& curve) {
  const int n = closed.segments_size();
  std::vector<double> start(static_cast<size_t>(n)), len(static_cast<size_t>(n));
  double loop = 0.0;
  for (int i = 0; i < n; ++i) {
    start[static_cast<size_t>(i)] = loop;
    loop += len[static_cast<size_t>(i)] = segment_length(closed.segments(i));
  }
  const double w = std::min(closed.bend_window(), loop);
  if (!(w > 0.0)) return;
  std::vector<double> inside(static_cast<size_t>(n), 0.0);
  for (int k = 0; k < 2 * n; ++k) {
    const double x = start[static_cast<size_t>(k / 2)] - (k % 2 == 0 ? 0.0 : w);
    double turn = 0.0;
    bool corner = false;  // an arc that is not gentle: the run rule decides beside it
    for (int i = 0; i < n; ++i) {
      if (!closed.segments(i).has_arc()) continue;
      const size_t u = static_cast<size_t>(i);
      inside[u] = overlap_on_loop(start[u], len[u], x, w, loop);
      if (inside[u] > 1e-9 && !gentle[u]) corner = true;
      turn += closed.segments(i).arc().angle_deg() * inside[u] / len[u];
    }
    if (corner || std::abs(turn) < closed.straight_bend_deg()) continue;
    for (int i = 0; i < n; ++i)
      if (inside[static_cast<size_t>(i)] > 1e-9 && turn_sign(closed, i) * turn > 0.0)
        curve[static_cast<size_t>(i)] = true;
  }
}

}  // namespace

double arc_length(const proto::Arc& arc) { return arc.radius() * std::abs(arc.angle_deg()) * kPi / 180.0; }

double segment_length(const proto::Segment& segment) {
  return segment.has_arc() ? arc_length(segment.arc()) : segment.straight().length();
}

std::vector<bool> straight_for_lanes(const proto::Track& closed) {
  const int n = closed.segments_size();
  std::vector<bool> straight(static_cast<size_t>(n), true), gentle(static_cast<size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    if (!closed.segments(i).has_arc()) continue;
    const proto::Arc& arc = closed.segments(i).arc();
    if (arc.lane_rule() != proto::LANE_RULE_AUTO) {
      straight[static_cast<size_t>(i)] = arc.lane_rule() == proto::LANE_RULE_STRAIGHT;
      continue;
    }
    gentle[static_cast<size_t>(i)] = run_bend(closed, i) < closed.straight_bend_deg();
    straight[static_cast<size_t>(i)] = gentle[static_cast<size_t>(i)];
  }
  std::vector<bool> window_curve(static_cast<size_t>(n), false);
  mark_window_bends(closed, gentle, window_curve);
  for (int i = 0; i < n; ++i)
    if (window_curve[static_cast<size_t>(i)]) straight[static_cast<size_t>(i)] = false;
  // A straight shorter than bend_window between two curves turning the same
  // way, one of them a window's, is part of the bend.
  std::vector<bool> out = straight;
  for (int i = 0; i < n; ++i) {
    const size_t prev = static_cast<size_t>((i + n - 1) % n), next = static_cast<size_t>((i + 1) % n);
    if (closed.segments(i).has_straight() && closed.segments(i).straight().length() < closed.bend_window() &&
        !straight[prev] && !straight[next] && (window_curve[prev] || window_curve[next]) &&
        turn_sign(closed, i - 1) == turn_sign(closed, i + 1))
      out[static_cast<size_t>(i)] = false;
  }
  return out;
}

}  // namespace pitwall
