// Minimum-curvature racing line, speed profile, file I/O (see raceline.h).
#include "common/raceline.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "common/rules.h"
#include "common/textproto.h"

namespace pitwall {

namespace {

constexpr double kG = 9.81;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Signed curvature of the circle through three points (0 when collinear).
double circle_curvature(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const double ab = (b - a).norm(), bc = (c - b).norm(), ac = (c - a).norm();
  const double den = ab * bc * ac;
  if (den < 1e-12) return 0.0;
  return 2.0 * cross2(b - a, c - b) / den;
}

size_t wrap_index(long i, size_t n) {
  const long m = static_cast<long>(n);
  return static_cast<size_t>(((i % m) + m) % m);
}

// Geometry of a closed polyline: segment lengths, headings, curvatures.
void loop_geometry(const std::vector<Eigen::Vector2d>& p, std::vector<double>& dist, std::vector<double>& heading,
                   std::vector<double>& curv) {
  const size_t n = p.size();
  dist.resize(n);
  heading.resize(n);
  curv.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& pm = p[wrap_index(static_cast<long>(i) - 1, n)];
    const Eigen::Vector2d& pp = p[(i + 1) % n];
    dist[i] = (pp - p[i]).norm();
    const Eigen::Vector2d d = pp - pm;
    heading[i] = std::atan2(d.y(), d.x());
    curv[i] = circle_curvature(pm, p[i], pp);
  }
}

// The minimiser of 0.5 n'Hn + g'n with the active stations (status != 0)
// fixed at their n.
Eigen::VectorXd active_set_minimiser(const Eigen::SparseMatrix<double>& H, const Eigen::VectorXd& g,
                                     const Eigen::VectorXd& n, const std::vector<int>& status,
                                     Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>& ldlt) {
  const Eigen::Index N = n.size();
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(H.nonZeros()) + static_cast<size_t>(N));
  Eigen::VectorXd rhs = -g;
  for (Eigen::Index k = 0; k < H.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(H, k); it; ++it) {
      const Eigen::Index r = it.row(), c = it.col();
      const bool ar = status[static_cast<size_t>(r)] != 0, ac = status[static_cast<size_t>(c)] != 0;
      if (!ar && !ac)
        trip.emplace_back(r, c, it.value());
      else if (!ar && ac)
        rhs(r) -= it.value() * n(c);
    }
  for (Eigen::Index i = 0; i < N; ++i)
    if (status[static_cast<size_t>(i)] != 0) {
      trip.emplace_back(i, i, 1.0);
      rhs(i) = n(i);
    }
  Eigen::SparseMatrix<double> K(N, N);
  K.setFromTriplets(trip.begin(), trip.end());
  ldlt.compute(K);
  if (ldlt.info() != Eigen::Success) throw std::runtime_error("racing line: QP factorisation failed");
  return ldlt.solve(rhs);
}

// Stationary on the active set: frees the station with the worst
// wrong-signed multiplier. False when there is none (a KKT point: optimal,
// the QP being convex).
bool release_worst(const Eigen::SparseMatrix<double>& H, const Eigen::VectorXd& g, const Eigen::VectorXd& n,
                   std::vector<int>& status) {
  const Eigen::VectorXd grad = H * n + g;
  Eigen::Index worst = -1;
  double worst_v = 1e-9;
  for (Eigen::Index i = 0; i < n.size(); ++i) {
    const int st = status[static_cast<size_t>(i)];
    const double v = st > 0 ? grad(i) : (st < 0 ? -grad(i) : 0.0);
    if (v > worst_v) {
      worst_v = v;
      worst = i;
    }
  }
  if (worst < 0) return false;
  status[static_cast<size_t>(worst)] = 0;
  return true;
}

// Moves the free stations of n the longest feasible step (at most 1) along
// d; a station that reaches a bound before the full step becomes active there.
void step_within_box(const Eigen::VectorXd& d, double b, Eigen::VectorXd& n, std::vector<int>& status) {
  const Eigen::Index N = n.size();
  double step = 1.0;
  for (Eigen::Index i = 0; i < N; ++i) {
    if (status[static_cast<size_t>(i)] != 0 || d(i) == 0.0) continue;
    const double lim = d(i) > 0 ? (b - n(i)) / d(i) : (-b - n(i)) / d(i);
    step = std::min(step, std::max(lim, 0.0));
  }
  n += step * d;
  for (Eigen::Index i = 0; i < N; ++i) {
    if (status[static_cast<size_t>(i)] != 0) continue;
    if (n(i) >= b - 1e-12) {
      n(i) = b;
      status[static_cast<size_t>(i)] = step < 1.0 ? 1 : status[static_cast<size_t>(i)];
    } else if (n(i) <= -b + 1e-12) {
      n(i) = -b;
      status[static_cast<size_t>(i)] = step < 1.0 ? -1 : status[static_cast<size_t>(i)];
    }
  }
}

// Convex QP min 0.5 n'Hn + g'n s.t. |n_i| <= b, primal active set.
// `status` (0 free, +1 at +b, -1 at -b) and `n` (feasible) are the warm start.
void box_qp(const Eigen::SparseMatrix<double>& H, const Eigen::VectorXd& g, double b, Eigen::VectorXd& n,
            std::vector<int>& status) {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  const int max_iter = static_cast<int>(6 * n.size()) + 50;
  for (int iter = 0; iter < max_iter; ++iter) {
    const Eigen::VectorXd d = active_set_minimiser(H, g, n, status, ldlt) - n;
    if (d.cwiseAbs().maxCoeff() < 1e-10) {
      if (!release_worst(H, g, n, status)) return;
      continue;
    }
    step_within_box(d, b, n, status);
  }
  throw std::runtime_error("racing line: active-set QP did not converge");
}

}  // namespace

double lateral_limit_at(const proto::Physics& p, double wear) {
  return ((1.0 - wear) * (p.max_g() - p.min_g()) + p.min_g()) * kG;
}

std::vector<double> speed_profile(const std::vector<double>& curvature, const std::vector<double>& distance,
                                  double lateral_limit, double max_accel, double max_brake, double top_speed) {
  const size_t n = curvature.size();
  if (distance.size() != n || n < 3)
    throw std::invalid_argument("speed_profile: need >= 3 stations, one distance each");
  std::vector<double> v(n, top_speed);
  for (size_t i = 0; i < n; ++i) {
    const double k = std::abs(curvature[i]);
    if (k > 1e-9) v[i] = std::min(top_speed, std::sqrt(lateral_limit / k));
  }
  for (int pass = 0; pass < 2; ++pass)
    for (size_t i = 0; i < n; ++i) {
      const size_t j = (i + 1) % n;
      v[j] = std::min(v[j], std::sqrt(v[i] * v[i] + 2.0 * max_accel * distance[i]));
    }
  for (int pass = 0; pass < 2; ++pass)
    for (size_t k = n; k-- > 0;) {
      const size_t j = (k + 1) % n;
      v[k] = std::min(v[k], std::sqrt(v[j] * v[j] + 2.0 * max_brake * distance[k]));
    }
  return v;
}

double profile_lap_time(const std::vector<double>& speed, const std::vector<double>& distance) {
  double t = 0.0;
  const size_t n = speed.size();
  for (size_t i = 0; i < n; ++i) t += 2.0 * distance[i] / std::max(speed[i] + speed[(i + 1) % n], 1e-6);
  return t;
}

// ---------------------------------------------------------------------------

const RacingLine::Station& RacingLine::station(int i) const { return stations_[wrap_index(i, stations_.size())]; }

void RacingLine::finish() {
  const size_t n = stations_.size();
  double acc = 0.0;
  for (size_t i = 0; i < n; ++i) {
    stations_[i].distance = acc;
    const Station& a = stations_[i];
    const Station& b = stations_[(i + 1) % n];
    acc += std::hypot(b.x - a.x, b.y - a.y);
  }
  length_ = acc;
}

RacingLine RacingLine::from_proto(const proto::RacingLine& msg) {
  RacingLine line;
  line.track_ = msg.track();
  const int n = msg.stations_size();
  if (n < 3) throw std::runtime_error("racing line: needs at least 3 stations, has " + std::to_string(n));
  if (!msg.has_centre_length() || !(msg.centre_length() > 0.0))
    throw std::runtime_error("racing line: centre_length must be positive");
  line.centre_length_ = msg.centre_length();
  line.spacing_ = line.centre_length_ / n;
  for (int i = 0; i < n; ++i) {
    const auto& st = msg.stations(i);
    if (std::abs(st.s() - i * line.spacing_) > 1e-3 * line.spacing_ + 1e-6)
      throw std::runtime_error("racing line: stations[" + std::to_string(i) + "].s = " + std::to_string(st.s()) +
                               " is not " + std::to_string(i * line.spacing_) + " (stations must be evenly spaced)");
    Station s;
    s.s = st.s();
    s.offset = st.offset();
    s.x = st.x();
    s.y = st.y();
    s.heading = st.heading();
    s.curvature = st.curvature();
    s.speed = st.speed();
    line.stations_.push_back(s);
  }
  line.finish();
  line.bound_ = msg.bound();
  line.lap_time_ = msg.lap_time();
  line.info_ = msg;
  line.info_.clear_stations();
  return line;
}

proto::RacingLine RacingLine::to_proto() const {
  proto::RacingLine msg = info_;
  msg.set_track(track_);
  msg.set_centre_length(centre_length_);
  msg.set_station_spacing(spacing_);
  msg.set_length(length_);
  msg.set_lap_time(lap_time_);
  msg.set_bound(bound_);
  msg.clear_stations();
  for (const Station& s : stations_) {
    auto* st = msg.add_stations();
    st->set_s(s.s);
    st->set_offset(s.offset);
    st->set_x(s.x);
    st->set_y(s.y);
    st->set_heading(s.heading);
    st->set_curvature(s.curvature);
    st->set_speed(s.speed);
    st->set_distance(s.distance);
  }
  return msg;
}

namespace {
struct Lerp {
  size_t i, j;
  double f;
};
Lerp lerp_at(double s, double spacing, double length, size_t n) {
  double w = std::fmod(s, length);
  if (w < 0) w += length;
  const double x = w / spacing;
  const double fl = std::floor(x);
  const size_t i = static_cast<size_t>(fl) % n;
  return {i, (i + 1) % n, x - fl};
}
}  // namespace

double RacingLine::offset_at(double s) const {
  const Lerp l = lerp_at(s, spacing_, centre_length_, stations_.size());
  return (1 - l.f) * stations_[l.i].offset + l.f * stations_[l.j].offset;
}

double RacingLine::speed_at(double s) const {
  const Lerp l = lerp_at(s, spacing_, centre_length_, stations_.size());
  return (1 - l.f) * stations_[l.i].speed + l.f * stations_[l.j].speed;
}

double RacingLine::curvature_at(double s) const {
  const Lerp l = lerp_at(s, spacing_, centre_length_, stations_.size());
  return (1 - l.f) * stations_[l.i].curvature + l.f * stations_[l.j].curvature;
}

Eigen::Vector2d RacingLine::point_at(double s) const {
  const Lerp l = lerp_at(s, spacing_, centre_length_, stations_.size());
  const Station& a = stations_[l.i];
  const Station& b = stations_[l.j];
  return {(1 - l.f) * a.x + l.f * b.x, (1 - l.f) * a.y + l.f * b.y};
}

std::vector<double> RacingLine::distances() const {
  std::vector<double> d(stations_.size());
  for (size_t i = 0; i < stations_.size(); ++i) {
    const Station& a = stations_[i];
    const Station& b = stations_[(i + 1) % stations_.size()];
    d[i] = std::hypot(b.x - a.x, b.y - a.y);
  }
  return d;
}

std::vector<double> RacingLine::curvatures() const {
  std::vector<double> k(stations_.size());
  for (size_t i = 0; i < stations_.size(); ++i) k[i] = stations_[i].curvature;
  return k;
}

// ---------------------------------------------------------------------------

namespace {

// The centre line sampled every ds metres: its points and left normals.
struct CentreSamples {
  double ds = 0.0;
  std::vector<Eigen::Vector2d> c, nor;
  size_t size() const { return c.size(); }
  Eigen::Vector2d at(size_t i, const Eigen::VectorXd& n) const {
    return c[i] + n(static_cast<Eigen::Index>(i)) * nor[i];
  }
};

CentreSamples sample_centre(const Track& track, double spacing) {
  const size_t N = static_cast<size_t>(std::max(8L, std::lround(track.length() / spacing)));
  CentreSamples cs;
  cs.ds = track.length() / static_cast<double>(N);
  cs.c.resize(N);
  cs.nor.resize(N);
  for (size_t i = 0; i < N; ++i) {
    const double s = static_cast<double>(i) * cs.ds;
    cs.c[i] = track.centre(s);
    const double h = track.heading(s);
    cs.nor[i] = Eigen::Vector2d(-std::sin(h), std::cos(h));
  }
  return cs;
}

// The curvature objective linearised at segment lengths `seg`:
// f = sum_i w_i |e_i + sum_k v_k n_k|^2 over k in {i-1, i, i+1}, w_i = 1 / seg_i^3;
// H its Hessian (halved), g its gradient (halved).
void curvature_qp(const CentreSamples& cs, const std::vector<double>& seg, Eigen::SparseMatrix<double>& H,
                  Eigen::VectorXd& g) {
  const size_t N = cs.size();
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(9 * N);
  g = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(N));
  for (size_t i = 0; i < N; ++i) {
    const size_t idx[3] = {wrap_index(static_cast<long>(i) - 1, N), i, (i + 1) % N};
    const Eigen::Vector2d v[3] = {cs.nor[idx[0]], -2.0 * cs.nor[i], cs.nor[idx[2]]};
    const Eigen::Vector2d e = cs.c[idx[0]] - 2.0 * cs.c[i] + cs.c[idx[2]];
    const double w = 1.0 / std::pow(seg[i], 3);
    for (int a = 0; a < 3; ++a) {
      g(static_cast<Eigen::Index>(idx[a])) += w * v[a].dot(e);
      for (int b = 0; b < 3; ++b)
        trip.emplace_back(static_cast<Eigen::Index>(idx[a]), static_cast<Eigen::Index>(idx[b]), w * v[a].dot(v[b]));
    }
  }
  H = Eigen::SparseMatrix<double>(static_cast<Eigen::Index>(N), static_cast<Eigen::Index>(N));
  H.setFromTriplets(trip.begin(), trip.end());  // duplicates are summed
}

// Mean adjacent segment length at every station of the line at offsets n.
void segment_lengths(const CentreSamples& cs, const Eigen::VectorXd& n, std::vector<double>& seg) {
  const size_t N = cs.size();
  std::vector<Eigen::Vector2d> p(N);
  for (size_t i = 0; i < N; ++i) p[i] = cs.at(i, n);
  for (size_t i = 0; i < N; ++i) {
    const double a = (p[i] - p[wrap_index(static_cast<long>(i) - 1, N)]).norm();
    const double b = (p[(i + 1) % N] - p[i]).norm();
    seg[i] = std::max(0.5 * (a + b), 1e-3);
  }
}

// The minimum-curvature offsets within +-bound: box QPs re-linearised at the
// new line's segment lengths until the offsets move less than 0.1 mm.
// `used` is set to the outer iterations run.
Eigen::VectorXd min_curvature_offsets(const CentreSamples& cs, double bound, int iterations, int& used) {
  const size_t N = cs.size();
  Eigen::VectorXd n = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(N));
  std::vector<int> status(N, 0);
  std::vector<double> seg(N, cs.ds);  // l_i, mean adjacent segment length
  used = 0;
  Eigen::SparseMatrix<double> H;
  Eigen::VectorXd g;
  for (int outer = 0; outer < std::max(1, iterations); ++outer) {
    ++used;
    curvature_qp(cs, seg, H, g);
    const Eigen::VectorXd before = n;
    box_qp(H, g, bound, n, status);
    segment_lengths(cs, n, seg);
    if (outer > 0 && (n - before).cwiseAbs().maxCoeff() < 1e-4) break;
  }
  return n;
}

}  // namespace

RacingLine optimise_racing_line(const Track& track, const RacingLineOptions& o) {
  const double bound = track.width() / 2.0 - o.kart_width / 2.0 - o.margin;
  if (!(bound > 0.0))
    throw std::invalid_argument("racing line: bound width/2 - kart_width/2 - margin must be positive");
  if (!(o.spacing > 0.0)) throw std::invalid_argument("racing line: spacing must be positive");
  const CentreSamples cs = sample_centre(track, o.spacing);
  const size_t N = cs.size();
  const double ds = cs.ds;
  int used = 0;
  const Eigen::VectorXd n = min_curvature_offsets(cs, bound, o.iterations, used);

  std::vector<Eigen::Vector2d> p(N);
  for (size_t i = 0; i < N; ++i) p[i] = cs.at(i, n);
  std::vector<double> dist, head, curv;
  loop_geometry(p, dist, head, curv);
  const double a_lat = lateral_limit_at(o.physics, o.wear);
  const auto& ph = o.physics;
  const std::vector<double> v = speed_profile(curv, dist, a_lat, ph.max_accel(), ph.max_brake(), ph.top_speed());
  std::vector<double> cdist, chead, ccurv;
  loop_geometry(cs.c, cdist, chead, ccurv);
  const std::vector<double> cv = speed_profile(ccurv, cdist, a_lat, ph.max_accel(), ph.max_brake(), ph.top_speed());

  RacingLine line;
  line.track_ = track.name();
  line.spacing_ = ds;
  line.centre_length_ = track.length();
  line.bound_ = bound;
  for (size_t i = 0; i < N; ++i) {
    RacingLine::Station st;
    st.s = static_cast<double>(i) * ds;
    st.offset = n(static_cast<Eigen::Index>(i));
    st.x = p[i].x();
    st.y = p[i].y();
    st.heading = head[i];
    st.curvature = curv[i];
    st.speed = v[i];
    line.stations_.push_back(st);
  }
  line.finish();
  line.lap_time_ = profile_lap_time(v, dist);
  auto& info = line.info_;
  info.set_track(track.name());
  info.set_station_spacing(ds);
  info.set_bound(bound);
  info.set_margin(o.margin);
  info.set_kart_width(o.kart_width);
  info.set_wear(o.wear);
  info.set_lateral_limit(a_lat);
  info.set_max_accel(ph.max_accel());
  info.set_max_brake(ph.max_brake());
  info.set_top_speed(ph.top_speed());
  info.set_centre_length(track.length());
  info.set_centre_lap_time(profile_lap_time(cv, cdist));
  info.set_iterations(static_cast<uint32_t>(used));
  return line;
}

RacingLine load_racing_line(const std::string& path) {
  proto::RacingLine msg;
  try {
    parse_text_file(path, msg);
    return RacingLine::from_proto(msg);
  } catch (const TextProtoError& e) {
    throw std::runtime_error(e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

void save_racing_line(const RacingLine& line, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "# Racing line of track \"" << line.track() << "\", written by pitwall-raceline (common/raceline.h).\n"
      << "# Minimum-curvature offsets at evenly spaced centre-line stations and the speed profile.\n";
  out << to_text(line.to_proto());
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::string racing_line_path(const std::string& track_path) {
  const std::string ext = ".track";
  if (track_path.size() > ext.size() && track_path.compare(track_path.size() - ext.size(), ext.size(), ext) == 0)
    return track_path.substr(0, track_path.size() - ext.size()) + ".raceline";
  return track_path + ".raceline";
}

int illegal_changes_per_lap(const Track& track, const RacingLine& line, int limit) {
  std::vector<double> offsets;
  for (int k = 0; k < track.num_checkpoints(); ++k) offsets.push_back(line.offset_at(track.checkpoint(k).s));
  return illegal_changes_per_lap(track, offsets, limit);
}

std::string lane_limit_note(const Track& track, const RacingLine& line) {
  const int limit = track.lane_change_limit(), n = illegal_changes_per_lap(track, line, limit);
  if (n == 0) return "";
  return "on the straights the racing line changes lane beyond the track's limit L = " + std::to_string(limit) + ", " +
         std::to_string(n) +
         " a lap (a kart that kept to it would break the rule there; the agents' lane guard holds a kart at the "
         "limit in its lane)";
}

}  // namespace pitwall
