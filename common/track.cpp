// Track model: building and validating the centre line, checkpoints and lanes
// from the protobuf description, and the geometric queries on it.
#include "common/track.h"

#include "common/limits.h"
#include "common/polyline_contact.h"
#include "common/textproto.h"
#include "common/track_author.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace pitwall {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

Eigen::Vector2d dir(double h) { return {std::cos(h), std::sin(h)}; }
Eigen::Vector2d left_of(double h) { return {-std::sin(h), std::cos(h)}; }

// Angle wrapped into [0, 2 pi).
double wrap_2pi(double a) {
  double r = std::fmod(a, kTwoPi);
  if (r < 0) r += kTwoPi;
  if (r >= kTwoPi) r = 0.0;
  return r;
}

// Angle wrapped into [-pi, pi].
double wrap_pi(double a) { return std::remainder(a, kTwoPi); }

[[noreturn]] void fail(const std::string& msg) { throw TrackError(msg); }

bool finite(double v) { return std::isfinite(v); }

}  // namespace

// ---------------------------------------------------------------------------
// Construction

namespace {

void validate_header(const proto::Track& spec) {
  if (!spec.has_name() || spec.name().empty()) fail("name: required");
  if (auto bad = range_violation(spec)) fail(*bad);
  if (!finite(spec.width()) || spec.width() <= 0) fail("width: " + fmt(spec.width()) + " must be positive");
  if (!finite(spec.checkpoint_spacing()) || spec.checkpoint_spacing() <= 0)
    fail("checkpoint_spacing: " + fmt(spec.checkpoint_spacing()) + " must be positive");
  if (!finite(spec.closure_tolerance()) || spec.closure_tolerance() < 0)
    fail("closure_tolerance: " + fmt(spec.closure_tolerance()) + " must not be negative");
  if (!finite(spec.start_x())) fail("start_x: must be finite");
  if (!finite(spec.start_y())) fail("start_y: must be finite");
  if (!finite(spec.start_heading_deg())) fail("start_heading_deg: must be finite");
}

const std::vector<double> kDefaultLanes = {-3.5, -1.25, 1.25, 3.5};

void validate_lanes(const proto::Track& spec) {
  const double half = spec.width() / 2.0;
  if (spec.lane_offsets_size() == 0) {
    for (double o : kDefaultLanes)
      if (std::abs(o) >= half)
        fail("lane_offsets: the default lanes (-3.5, -1.25, 1.25, 3.5) do not fit inside the width " +
             fmt(spec.width()) + "; list the lanes explicitly");
    return;
  }
  for (int i = 0; i < spec.lane_offsets_size(); ++i) {
    const double o = spec.lane_offsets(i);
    const std::string f = "lane_offsets[" + std::to_string(i) + "]: ";
    if (!finite(o)) fail(f + "must be finite");
    if (std::abs(o) >= half) fail(f + fmt(o) + " is outside the track (half width " + fmt(half) + ")");
    if (i > 0 && o <= spec.lane_offsets(i - 1))
      fail(f + fmt(o) + " must be greater than lane_offsets[" + std::to_string(i - 1) + "] (" +
           fmt(spec.lane_offsets(i - 1)) + ")");
  }
}

void validate_straight(const proto::Straight& st, const std::string& f) {
  if (st.solve()) {
    if (st.has_length()) fail(f + ".straight: give a length or solve: true, not both");
    if (st.has_checkpoints() && st.checkpoints() < 1) fail(f + ".straight.checkpoints: must be at least 1");
    return;
  }
  if (!st.has_length()) fail(f + ".straight.length: required (or solve: true)");
  if (!finite(st.length()) || st.length() <= 0) fail(f + ".straight.length: " + fmt(st.length()) + " must be positive");
  if (st.has_checkpoints() && st.checkpoints() < 1) fail(f + ".straight.checkpoints: must be at least 1");
}

void validate_arc(const proto::Arc& arc, const std::string& f, double half) {
  if (!arc.has_radius()) fail(f + ".arc.radius: required");
  if (!arc.has_angle_deg()) fail(f + ".arc.angle_deg: required");
  if (!finite(arc.radius()) || arc.radius() <= half)
    fail(f + ".arc.radius: " + fmt(arc.radius()) + " must exceed half the track width (" + fmt(half) + ")");
  if (!finite(arc.angle_deg()) || arc.angle_deg() == 0.0 || std::abs(arc.angle_deg()) > 360.0)
    fail(f + ".arc.angle_deg: " + fmt(arc.angle_deg()) + " must be non-zero and at most 360 in magnitude");
  if (arc.has_checkpoints() && arc.checkpoints() < 1) fail(f + ".arc.checkpoints: must be at least 1");
}

void validate_segments(const proto::Track& spec) {
  if (spec.segments_size() == 0) fail("segments: at least one segment is required");
  for (int i = 0; i < spec.segments_size(); ++i) {
    const proto::Segment& seg = spec.segments(i);
    const std::string f = "segments[" + std::to_string(i) + "]";
    if (seg.has_straight())
      validate_straight(seg.straight(), f);
    else if (seg.has_arc())
      validate_arc(seg.arc(), f, spec.width() / 2.0);
    else
      fail(f + ": must be a straight or an arc");
  }
}

// The number of checkpoints (sections) of a valid segment of `spec`: a
// straight's at checkpoint_spacing, an arc's one per 45 degrees begun (the
// paper's curves), more where those would be farther apart than
// curve_spacing along the centre line (a wide sweeper).
int sections_of(const proto::Segment& seg, const proto::Track& spec) {
  if (seg.has_straight()) {
    const proto::Straight& st = seg.straight();
    if (st.has_checkpoints()) return static_cast<int>(st.checkpoints());
    return std::max(1, static_cast<int>(std::lround(st.length() / spec.checkpoint_spacing())));
  }
  const proto::Arc& arc = seg.arc();
  if (arc.has_checkpoints()) return static_cast<int>(arc.checkpoints());
  const double by_angle = std::ceil(std::abs(arc.angle_deg()) / 45.0 - 1e-9);
  const double by_length = std::ceil(arc_length(arc) / spec.curve_spacing() - 1e-9);
  return std::max({1, static_cast<int>(by_angle), static_cast<int>(by_length)});
}

// The sizes the track would produce, checked before anything is built: the
// centre-line length (the walls get a sample every kWallSpacing metres of it,
// so at most 2 * kMaxTrackLength / kWallSpacing + segments points each) and
// the checkpoints.
void validate_sizes(const proto::Track& spec) {
  double length = 0.0;
  uint64_t checkpoints = 0;
  for (const proto::Segment& seg : spec.segments()) {
    length += segment_length(seg);
    checkpoints += static_cast<uint64_t>(sections_of(seg, spec));
  }
  if (length > kMaxTrackLength)
    fail("segments: the centre line is " + fmt(length) + " m long, at most " + fmt(kMaxTrackLength) + " m allowed");
  if (checkpoints > static_cast<uint64_t>(kMaxCheckpoints))
    fail("segments: " + std::to_string(checkpoints) + " checkpoints in all, at most " +
         std::to_string(kMaxCheckpoints) + " allowed (segments[].checkpoints, checkpoint_spacing, curve_spacing)");
}

}  // namespace

Track Track::from_proto(const proto::Track& spec) {
  validate_header(spec);
  validate_lanes(spec);
  if (spec.centre_points_size() == 0) {
    validate_segments(spec);
    validate_sizes(spec);  // solved straights counted as 0 m
  }
  proto::Track closed = close_track(spec);
  validate_segments(closed);
  validate_sizes(closed);
  Track t;
  t.spec_ = std::move(closed);
  if (spec.lane_offsets_size() == 0)
    t.lane_offsets_ = kDefaultLanes;
  else
    t.lane_offsets_.assign(spec.lane_offsets().begin(), spec.lane_offsets().end());
  const Pose end = t.build_centre_line();
  t.check_closure(end);
  t.check_walls();
  t.check_clearance();
  return t;
}

Track::Pose Track::build_centre_line() {
  Pose pose{{spec_.start_x(), spec_.start_y()}, spec_.start_heading_deg() * kPi / 180.0, 0.0};
  const std::vector<bool> lane_straight = straight_for_lanes(spec_);
  double s = 0.0;
  for (int i = 0; i < spec_.segments_size(); ++i) {
    const proto::Segment& seg = spec_.segments(i);
    Piece piece;
    piece.s0 = s;
    piece.p0 = pose.p;
    piece.heading0 = pose.heading;
    double angle = 0.0, radius = 0.0;
    if (seg.has_straight()) {
      piece.length = seg.straight().length();
      piece.curvature = 0.0;
    } else {
      angle = seg.arc().angle_deg() * kPi / 180.0;
      radius = seg.arc().radius();
      piece.length = radius * std::abs(angle);
      piece.curvature = (angle > 0 ? 1.0 : -1.0) / radius;
    }
    pieces_.push_back(piece);
    add_checkpoints(piece, sections_of(seg, spec_), angle, radius, lane_straight[static_cast<size_t>(i)]);
    // Advance to the end of the piece.
    if (seg.has_straight()) {
      pose.p += piece.length * dir(pose.heading);
    } else {
      const Eigen::Vector2d c = pose.p + left_of(pose.heading) / piece.curvature;
      pose.heading += angle;
      pose.p = c - left_of(pose.heading) / piece.curvature;
      pose.turned += angle;
    }
    s += piece.length;
  }
  length_ = s;
  // Fill in the checkpoint geometry now that the pieces exist.
  for (Checkpoint& cp : checkpoints_) {
    cp.centre = centre(cp.s);
    const double hh = heading(cp.s);
    cp.tangent = dir(hh);
    cp.normal = left_of(hh);
  }
  return pose;
}

void Track::add_checkpoints(const Piece& piece, int n, double angle, double radius, bool lane_straight) {
  const bool straight = piece.curvature == 0.0;
  const double sec_len = piece.length / n;
  for (int k = 0; k < n; ++k) {
    Checkpoint cp;
    cp.index = static_cast<int>(checkpoints_.size());
    cp.s = piece.s0 + k * sec_len;
    cp.type = lane_straight ? SectionType::Straight : SectionType::Curve;
    cp.length = sec_len;
    cp.angle = angle / n;
    cp.radius = radius;
    cp.lane_radius.reserve(lane_offsets_.size());
    for (double o : lane_offsets_) cp.lane_radius.push_back(straight ? 0.0 : (angle > 0 ? radius - o : radius + o));
    checkpoints_.push_back(std::move(cp));
  }
}

void Track::check_closure(const Pose& end) const {
  const double gap = (end.p - Eigen::Vector2d(spec_.start_x(), spec_.start_y())).norm();
  if (gap > spec_.closure_tolerance())
    fail("segments: centre line does not close: ends " + fmt(gap) + " m from the start");
  const double h_start = spec_.start_heading_deg() * kPi / 180.0;
  const double dh = std::abs(wrap_pi(end.heading - h_start)) * 180.0 / kPi;
  if (dh > spec_.closure_tolerance())
    fail("segments: centre line does not close: ends with heading " + fmt(dh) +
         " deg off the start heading (net turning " + fmt(end.turned * 180.0 / kPi) + " deg)");
  if (std::abs(std::abs(end.turned) - kTwoPi) > 1e-6)
    fail("segments: centre line must turn once around (net turning +-360 deg), turns " + fmt(end.turned * 180.0 / kPi) +
         " deg");
}

// The walls as Box2D gets them (polyline(+-width / 2, kWallSpacing)) must not
// touch or cross anywhere: an exact segment test, through vertices too.
void Track::check_walls() const {
  const double half = width() / 2.0;
  const std::vector<std::vector<Eigen::Vector2d>> walls{polyline(half, kWallSpacing), polyline(-half, kWallSpacing)};
  const auto contact = first_contact(walls);
  if (!contact) return;
  const std::vector<double> s = sample_s(kWallSpacing);
  const char* wall[] = {"left wall", "right wall"};
  const std::string what = contact->a.line == contact->b.line
                               ? std::string(wall[contact->a.line]) + " crosses itself"
                               : std::string(wall[contact->a.line]) + " crosses the " + wall[contact->b.line];
  fail("segments: " + what + " near s = " + fmt(s[contact->a.index]) + " and s = " + fmt(s[contact->b.index]) +
       " (the track overlaps itself)");
}

std::vector<double> Track::sample_s(double ds) const {
  std::vector<double> s;
  for (const Piece& pc : pieces_) {
    const int m = std::max(1, static_cast<int>(std::ceil(pc.length / ds)));
    for (int k = 0; k < m; ++k) s.push_back(pc.s0 + pc.length * k / m);
  }
  return s;
}

int Track::piece_index(double s) const { return static_cast<int>(&piece_at(s) - pieces_.data()); }

// Two parts of the track closer than width + min_clearance centre to centre
// (common/polyline_contact: closest_other_pass on the centre line sampled
// every kClearanceSpacing metres): refused, naming both places.
void Track::check_clearance() const {
  const double need = width() + spec_.min_clearance();
  const std::vector<double> s = sample_s(kClearanceSpacing);
  std::vector<Eigen::Vector2d> c;
  c.reserve(s.size());
  for (double v : s) c.push_back(centre(v));
  const auto pair = closest_other_pass(c, need);
  if (!pair) return;
  const double a = s[pair->i], b = s[pair->j];
  fail("segments: two parts of the track are too close: near s = " + fmt(a) + " (segments[" +
       std::to_string(piece_index(a)) + "]) and s = " + fmt(b) + " (segments[" + std::to_string(piece_index(b)) +
       "]) the centre lines are " + fmt(pair->distance) + " m apart, " + fmt(pair->distance - width()) +
       " m between the walls; min_clearance is " + fmt(spec_.min_clearance()) + " m");
}

Track Track::load(const std::string& path) {
  proto::Track spec;
  try {
    // Missing required fields are reported by from_proto, by field name.
    parse_text(read_file(path), path, spec, /*require_all=*/false);
  } catch (const TextProtoError& e) {
    throw TrackError(e.what());
  }
  try {
    return from_proto(spec);
  } catch (const TrackError& e) {
    throw TrackError(path + ": " + e.what());
  }
}

// ---------------------------------------------------------------------------
// Queries

const Checkpoint& Track::checkpoint(int k) const {
  const int n = num_checkpoints();
  int i = k % n;
  if (i < 0) i += n;
  return checkpoints_[static_cast<size_t>(i)];
}

double Track::lane_distance(int a, int b) const { return std::abs(lane_offset(a) - lane_offset(b)); }

double Track::wrap(double s) const {
  if (s >= 0.0 && s < length_) return s;
  double r = std::fmod(s, length_);
  if (r < 0) r += length_;
  if (r >= length_) r = 0.0;
  return r;
}

double Track::forward_distance(double s_from, double s_to) const { return wrap(s_to - s_from); }

double Track::signed_gap(double s_a, double s_b) const {
  double d = wrap(s_b - s_a);
  if (d >= 0.5 * length_) d -= length_;
  return d;
}

const Track::Piece& Track::piece_at(double s) const {
  const double w = wrap(s);
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), w, [](double v, const Piece& pc) { return v < pc.s0; });
  if (it == pieces_.begin()) return pieces_.front();
  return *(it - 1);
}

Eigen::Vector2d Track::centre(double s) const {
  const double w = wrap(s);
  const Piece& pc = piece_at(w);
  const double t = w - pc.s0;
  if (pc.curvature == 0.0) return pc.p0 + t * dir(pc.heading0);
  const Eigen::Vector2d c = pc.p0 + left_of(pc.heading0) / pc.curvature;
  return c - left_of(pc.heading0 + pc.curvature * t) / pc.curvature;
}

double Track::heading(double s) const {
  const double w = wrap(s);
  const Piece& pc = piece_at(w);
  return wrap_pi(pc.heading0 + pc.curvature * (w - pc.s0));
}

double Track::curvature(double s) const { return piece_at(s).curvature; }

Eigen::Vector2d Track::point(double s, double offset) const { return centre(s) + offset * left_of(heading(s)); }

double Track::radius_at(double s, double offset) const {
  const double k = curvature(s);
  if (k == 0.0) return 0.0;
  return k > 0 ? 1.0 / k - offset : -1.0 / k + offset;
}

int Track::checkpoint_at(double s) const {
  const double w = wrap(s);
  auto it = std::upper_bound(checkpoints_.begin(), checkpoints_.end(), w,
                             [](double v, const Checkpoint& cp) { return v < cp.s; });
  if (it == checkpoints_.begin()) return 0;
  return static_cast<int>(it - checkpoints_.begin()) - 1;
}

int Track::lane_at(double offset) const {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < lane_offsets_.size(); ++i) {
    const double d = std::abs(offset - lane_offsets_[i]);
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

namespace {

struct Candidate {
  double t = 0;   // arc length inside the piece
  double d2 = 0;  // squared distance
};

// Closest point to p of the straight from p0 in direction heading0, with the
// arc length t restricted to [ta, tb].
Candidate closest_on_straight(const Eigen::Vector2d& p0, double heading0, const Eigen::Vector2d& p, double ta,
                              double tb) {
  Candidate c;
  const Eigen::Vector2d u = dir(heading0);
  c.t = std::clamp((p - p0).dot(u), ta, tb);
  c.d2 = (p0 + c.t * u - p).squaredNorm();
  return c;
}

// The same for the arc from p0 leaving at heading0 with signed curvature k.
Candidate closest_on_arc(const Eigen::Vector2d& p0, double heading0, double k, const Eigen::Vector2d& p, double ta,
                         double tb) {
  Candidate c;
  const double R = 1.0 / std::abs(k);
  const Eigen::Vector2d cen = p0 + left_of(heading0) / k;
  const Eigen::Vector2d v = p - cen;
  const double vn = v.norm();
  if (vn > 1e-12) {
    const double phi = std::atan2(v.y(), v.x());
    // Point on the circle at heading h lies in direction h - pi/2 (left
    // turn) or h + pi/2 (right turn) from the centre.
    const double h = k > 0 ? phi + kPi / 2 : phi - kPi / 2;
    const double dh = k > 0 ? wrap_2pi(h - heading0) : wrap_2pi(heading0 - h);
    const double t = dh * R;
    if (t >= ta && t <= tb) {
      c.t = t;
      c.d2 = (vn - R) * (vn - R);
      return c;
    }
  }
  // Outside [ta, tb]: the nearer end.
  auto dist2_at = [&](double t) {
    const Eigen::Vector2d q = cen - left_of(heading0 + k * t) / k;
    return (q - p).squaredNorm();
  };
  const double da = dist2_at(ta), db = dist2_at(tb);
  if (da <= db) {
    c.t = ta;
    c.d2 = da;
  } else {
    c.t = tb;
    c.d2 = db;
  }
  return c;
}

}  // namespace

TrackPoint Track::project(const Eigen::Vector2d& p, std::optional<double> s_hint, double search) const {
  double best_d2 = std::numeric_limits<double>::infinity();
  double best_s = 0.0;

  // Closest point of piece `pc` to p with t restricted to [ta, tb].
  auto on_piece = [&](const Piece& pc, double ta, double tb) {
    const Candidate c = pc.curvature == 0.0 ? closest_on_straight(pc.p0, pc.heading0, p, ta, tb)
                                            : closest_on_arc(pc.p0, pc.heading0, pc.curvature, p, ta, tb);
    if (c.d2 < best_d2) {
      best_d2 = c.d2;
      best_s = pc.s0 + c.t;
    }
  };

  // Search the pieces overlapping [a, b] with 0 <= a <= b <= length.
  auto search_range = [&](double a, double b) {
    auto it = std::upper_bound(pieces_.begin(), pieces_.end(), a, [](double v, const Piece& pc) { return v < pc.s0; });
    size_t i = it == pieces_.begin() ? 0 : static_cast<size_t>(it - pieces_.begin()) - 1;
    for (; i < pieces_.size() && pieces_[i].s0 <= b; ++i) {
      const Piece& pc = pieces_[i];
      const double ta = std::max(0.0, a - pc.s0), tb = std::min(pc.length, b - pc.s0);
      if (ta <= tb) on_piece(pc, ta, tb);
    }
  };

  if (!s_hint || !std::isfinite(*s_hint) || 2.0 * search >= length_) {
    for (const Piece& pc : pieces_) on_piece(pc, 0.0, pc.length);
  } else {
    const double h = wrap(*s_hint);
    const double a = h - search, b = h + search;
    if (a < 0.0) {
      search_range(0.0, b);
      search_range(a + length_, length_);
    } else if (b > length_) {
      search_range(a, length_);
      search_range(0.0, b - length_);
    } else {
      search_range(a, b);
    }
  }

  TrackPoint tp;
  tp.s = wrap(best_s);
  tp.heading = heading(tp.s);
  const Eigen::Vector2d d = p - centre(tp.s);
  const double side = d.dot(left_of(tp.heading));
  tp.offset = side >= 0 ? std::sqrt(best_d2) : -std::sqrt(best_d2);
  return tp;
}

std::vector<Eigen::Vector2d> Track::polyline(double offset, double ds) const {
  std::vector<Eigen::Vector2d> out;
  if (!(ds > 0)) ds = 0.5;
  for (const Piece& pc : pieces_) {
    const int m = std::max(1, static_cast<int>(std::ceil(pc.length / ds)));
    for (int k = 0; k < m; ++k) {
      const double t = pc.length * k / m;
      const double h = pc.heading0 + pc.curvature * t;
      Eigen::Vector2d c;
      if (pc.curvature == 0.0) {
        c = pc.p0 + t * dir(pc.heading0);
      } else {
        c = pc.p0 + left_of(pc.heading0) / pc.curvature - left_of(h) / pc.curvature;
      }
      out.push_back(c + offset * left_of(h));
    }
  }
  return out;
}

}  // namespace pitwall
