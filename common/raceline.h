// Racing line: an offline minimum-curvature path inside the track with a
// speed profile, stored beside the track as tracks/<name>.raceline
// (proto/raceline.proto, text format).
//
// Optimiser (optimise_racing_line):
//   Stations i = 0..N-1 every ~spacing metres of the centre line (N =
//   round(length / spacing), so exactly length / N apart), centre point c_i,
//   left normal N_i; the line is p_i = c_i + n_i N_i with the lateral offsets
//   n_i bounded by |n_i| <= b = width/2 - kart_width/2 - margin.
//   Curvature at station i is approximated by the second difference
//   kappa_i ~ |p_{i+1} - 2 p_i + p_{i-1}| / l_i^2, l_i the mean length of the
//   two adjacent segments, and the objective is the integral of kappa^2,
//       f(n) = sum_i |p_{i+1} - 2 p_i + p_{i-1}|^2 / l_i^3,
//   which is QUADRATIC in n for fixed l_i (p is linear in n along fixed
//   normals). So each outer iteration is a convex box-constrained QP, solved
//   exactly by a primal active-set method (Eigen SimplicialLDLT on the sparse,
//   pentadiagonal-cyclic Hessian restricted to the free stations; blocking
//   bounds added one step at a time, bounds with a wrong-signed multiplier
//   released). The outer loop re-linearises: the segment lengths l_i of the
//   previous solution become the next weights (the first iteration uses the
//   centre-line spacing), `iterations` times or until max |dn| < 1e-4 m.
//   The QP is warm-started from the previous solution and active set.
//
// Speed profile (speed_profile): v_i <= min(top, sqrt(a_lat / |kappa_i|)),
//   then a forward pass v_{i+1} <= sqrt(v_i^2 + 2 a_acc d_i) and a backward
//   pass v_i <= sqrt(v_{i+1}^2 + 2 a_brake d_i), each run twice around the
//   closed loop so the limits wrap across the start line. a_lat is the
//   lateral limit at the given tyre wear: ((1 - wear)(max_g - min_g) + min_g) g
//   (config defaults: wear 0.25 -> 15.94 m/s^2; accel 7, brake 16, top 15).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/raceline.pb.h"

namespace pitwall {

struct RacingLineOptions {
  double spacing = 1.0;     // centre-line metres between stations (about)
  double kart_width = 0.9;  // config.physics.width default
  double margin = 1.0;      // metres kept between the kart's side and the wall
  int iterations = 20;      // outer re-linearisations (stops earlier once max |dn| < 1e-4 m)
  double wear = 0.25;       // tyre wear of the speed profile (config initial_wear default)
  proto::Physics physics;   // max_g, min_g, max_accel, max_brake, top_speed (defaults)
};

// Lateral limit at tyre wear `wear` (same formula as the server's physics).
double lateral_limit_at(const proto::Physics& physics, double wear);

// Forward-backward speed profile on a closed loop. curvature[i] at station
// i, distance[i] from station i to i+1 (the last wraps to station 0).
std::vector<double> speed_profile(const std::vector<double>& curvature, const std::vector<double>& distance,
                                  double lateral_limit, double max_accel, double max_brake, double top_speed);
// Time to drive the loop at that profile (trapezoidal in 1/v per segment).
double profile_lap_time(const std::vector<double>& speed, const std::vector<double>& distance);

class RacingLine {
 public:
  struct Station {
    double s = 0, offset = 0, x = 0, y = 0, heading = 0, curvature = 0, speed = 0, distance = 0;
  };

  RacingLine() = default;
  static RacingLine from_proto(const proto::RacingLine& msg);  // throws std::runtime_error when malformed
  proto::RacingLine to_proto() const;

  const std::string& track() const { return track_; }
  int size() const { return static_cast<int>(stations_.size()); }
  const Station& station(int i) const;  // i modulo size()
  const std::vector<Station>& stations() const { return stations_; }
  double spacing() const { return spacing_; }  // centre-line metres between stations
  double centre_length() const { return centre_length_; }
  double length() const { return length_; }  // racing-line lap length
  double lap_time() const { return lap_time_; }
  double bound() const { return bound_; }
  const proto::RacingLine& info() const { return info_; }  // generation parameters (stations cleared)

  // Interpolated in centre-line arc length s (wrapped).
  double offset_at(double s) const;
  double speed_at(double s) const;
  double curvature_at(double s) const;
  Eigen::Vector2d point_at(double s) const;

  // Segment lengths of the line (station i to i+1) and curvatures, for
  // profiles at other limits (e.g. the current tyre wear).
  std::vector<double> distances() const;
  std::vector<double> curvatures() const;

 private:
  friend RacingLine optimise_racing_line(const Track&, const RacingLineOptions&);
  void finish();  // fills distance / length from x, y

  std::string track_;
  std::vector<Station> stations_;
  double spacing_ = 1.0, centre_length_ = 0.0, length_ = 0.0, lap_time_ = 0.0, bound_ = 0.0;
  proto::RacingLine info_;
};

// The optimiser described above. Throws std::invalid_argument when the
// bound is not positive.
RacingLine optimise_racing_line(const Track& track, const RacingLineOptions& options = {});

// Text-format file I/O. load throws std::runtime_error naming the path.
RacingLine load_racing_line(const std::string& path);
void save_racing_line(const RacingLine& line, const std::string& path);

// tracks/<name>.track -> tracks/<name>.raceline (any other name: + ".raceline").
std::string racing_line_path(const std::string& track_path);

// The lane changes beyond `limit` a lap of a kart that keeps to the line,
// as the referee counts them at the checkpoints (common/rules.h).
int illegal_changes_per_lap(const Track& track, const RacingLine& line, int limit);

// What the tools say when that count is above 0 for the track's own L, else "".
std::string lane_limit_note(const Track& track, const RacingLine& line);

}  // namespace pitwall
