// Track model: centre line of straight and arc segments, checkpoints, lanes.
//
// Geometry is in metres and radians, world frame x right, y up. Arc length s
// runs along the centre line from the start point in [0, length()). A lateral
// offset is signed, positive to the left of the direction of travel.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "proto/track.pb.h"

namespace pitwall {

// Thrown for a track file or message that cannot describe a track; what()
// names the offending field, e.g. "segments[3].arc.radius: must exceed half the width (5)".
class TrackError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sizes a track may produce, checked before it is built.
inline constexpr double kMaxTrackLength = 50'000.0;  // centre line, metres
inline constexpr int kMaxCheckpoints = 10'000;
// The walls' sample spacing along the centre line (Box2D's wall chains).
inline constexpr double kWallSpacing = 0.5;
// The centre line's sample spacing of the clearance check.
inline constexpr double kClearanceSpacing = 1.0;

enum class SectionType { Straight, Curve };

// The paper's checkpoint c_k and the section from it to c_{k+1}.
struct Checkpoint {
  int index = 0;
  double s = 0.0;                 // arc length of the checkpoint on the centre line
  Eigen::Vector2d centre{0, 0};   // centre-line point
  Eigen::Vector2d tangent{1, 0};  // unit direction of travel
  Eigen::Vector2d normal{0, 1};   // unit, to the left
  // y(k): type of the section [c_k, c_{k+1}) for the rules: Straight on
  // straights and on gentle bends (track_author.h: straight_for_lanes); the
  // geometry below stays the arc's.
  SectionType type = SectionType::Straight;
  double length = 0.0;              // centre-line length of that section (upsilon_{k,k+1} on straights)
  double angle = 0.0;               // signed central angle of the section (theta_k), 0 on straight pieces
  double radius = 0.0;              // centre-line radius of the section, 0 on straight pieces
  std::vector<double> lane_radius;  // radius of each lane on the section, 0 on straight pieces
};

// A point expressed in track coordinates.
struct TrackPoint {
  double s = 0.0;        // arc length of the closest centre-line point
  double offset = 0.0;   // signed distance to it (q = |offset|)
  double heading = 0.0;  // direction of travel of the centre line at s
};

class Track {
 public:
  // Resolves the authoring forms (track_author.h), builds and validates:
  // the loop closes, the walls do not touch, two parts of the track keep
  // min_clearance between their walls.
  static Track from_proto(const proto::Track& spec);  // throws TrackError
  static Track load(const std::string& path);         // text format; throws TrackError

  // The closed spec: plain segments only (solved lengths filled in, the
  // centre_points polygon replaced by its segments); loads to this track.
  const proto::Track& spec() const { return spec_; }
  const std::string& name() const { return spec_.name(); }
  double length() const { return length_; }
  double width() const { return spec_.width(); }
  int lane_change_limit() const { return static_cast<int>(spec_.lane_change_limit()); }

  int num_checkpoints() const { return static_cast<int>(checkpoints_.size()); }
  const Checkpoint& checkpoint(int k) const;  // k is taken modulo num_checkpoints()
  const std::vector<Checkpoint>& checkpoints() const { return checkpoints_; }

  int num_lanes() const { return static_cast<int>(lane_offsets_.size()); }
  double lane_offset(int lane) const { return lane_offsets_.at(static_cast<size_t>(lane)); }
  const std::vector<double>& lane_offsets() const { return lane_offsets_; }
  // Distance between two lane centres (the paper's w_l |a_k - a_{k+1}|).
  double lane_distance(int a, int b) const;

  // Centre-line geometry at arc length s (wrapped into [0, length)).
  Eigen::Vector2d centre(double s) const;
  double heading(double s) const;
  double curvature(double s) const;  // signed, 1/m, positive turning left
  Eigen::Vector2d point(double s, double offset) const;
  // Radius of the path at lateral offset `offset` at s (0 on a straight).
  double radius_at(double s, double offset) const;

  // Closest centre-line point. With a hint, only the neighbourhood of the hint
  // (+-search metres) is searched, which keeps the answer on the right part of
  // the track where two parts pass close to each other.
  TrackPoint project(const Eigen::Vector2d& p, std::optional<double> s_hint = std::nullopt, double search = 15.0) const;

  // p: index of the last checkpoint at or before arc length s.
  int checkpoint_at(double s) const;
  // z: the lane whose centre is nearest to the offset.
  int lane_at(double offset) const;
  // y: true when the section starting at checkpoint k is a straight.
  bool is_straight(int k) const { return checkpoint(k).type == SectionType::Straight; }

  // s_to - s_from wrapped into [0, length).
  double forward_distance(double s_from, double s_to) const;
  // s_b - s_a wrapped into [-length/2, length/2).
  double signed_gap(double s_a, double s_b) const;
  double wrap(double s) const;

  // Closed polyline at lateral offset `offset` sampled about every `ds` metres
  // (walls: offset = +-width/2). First point is not repeated at the end.
  std::vector<Eigen::Vector2d> polyline(double offset, double ds = kWallSpacing) const;

 private:
  struct Piece {  // one segment of the centre line
    double s0 = 0, length = 0;
    Eigen::Vector2d p0{0, 0};
    double heading0 = 0;
    double curvature = 0;  // 0 on straights
  };
  const Piece& piece_at(double s) const;
  // Where the centre line ends: position, heading and the net turning (rad).
  struct Pose {
    Eigen::Vector2d p{0, 0};
    double heading = 0.0;
    double turned = 0.0;
  };
  // Construction from a validated spec_ and lane_offsets_: pieces and checkpoints.
  Pose build_centre_line();
  void add_checkpoints(const Piece& piece, int n, double angle, double radius, bool lane_straight);
  // Validation of the geometry built: the centre line closes, the walls do
  // not touch, other parts of the track stay min_clearance away.
  void check_closure(const Pose& end) const;
  void check_walls() const;
  void check_clearance() const;
  // Arc length of each sample of polyline(offset, ds), in its order.
  std::vector<double> sample_s(double ds) const;
  int piece_index(double s) const;  // the segment of the closed spec at s

  proto::Track spec_;
  std::vector<Piece> pieces_;
  std::vector<Checkpoint> checkpoints_;
  std::vector<double> lane_offsets_;
  double length_ = 0.0;
};

}  // namespace pitwall
