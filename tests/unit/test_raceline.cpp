// Racing line (common/raceline.h): the committed files are inside the bounds
// everywhere, the profile and I/O are right, and a kart following the racing
// line laps faster in the simulator than the same tracker on the centre line.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "common/raceline.h"
#include "server/race_sim.h"

using namespace pitwall;

namespace {

std::string track_file(const std::string& name) {
  return std::string(PITWALL_SOURCE_DIR) + "/tracks/" + name + ".track";
}

// Pure pursuit along a path given as an offset function of the centre-line
// arc length, with a speed profile from that path's own curvature (the same
// forward-backward pass for both paths, at 0.85 of the lateral limit).
class PathFollower {
 public:
  PathFollower(const Track& track, std::function<double(double)> offset, const proto::Physics& ph, double wear)
      : track_(track), offset_(std::move(offset)) {
    const int n = static_cast<int>(std::lround(track.length()));
    ds_ = track.length() / n;
    std::vector<Eigen::Vector2d> p(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) p[static_cast<size_t>(i)] = track.point(i * ds_, offset_(i * ds_));
    std::vector<double> k(static_cast<size_t>(n)), d(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = p[static_cast<size_t>((i + n - 1) % n)];
      const Eigen::Vector2d& b = p[static_cast<size_t>(i)];
      const Eigen::Vector2d& c = p[static_cast<size_t>((i + 1) % n)];
      const double cr = (b - a).x() * (c - b).y() - (b - a).y() * (c - b).x();
      k[static_cast<size_t>(i)] = 2.0 * cr / ((b - a).norm() * (c - b).norm() * (c - a).norm());
      d[static_cast<size_t>(i)] = (c - b).norm();
    }
    // Curvature over the kart's length counts (corner entry): max over +-1 station.
    std::vector<double> km(k.size());
    for (int i = 0; i < n; ++i)
      km[static_cast<size_t>(i)] =
          std::max({std::abs(k[static_cast<size_t>((i + n - 1) % n)]), std::abs(k[static_cast<size_t>(i)]),
                    std::abs(k[static_cast<size_t>((i + 1) % n)])});
    v_ = speed_profile(km, d, 0.85 * lateral_limit_at(ph, wear), ph.max_accel(), 0.6 * ph.max_brake(), ph.top_speed());
  }

  Controls control(const proto::KartState& me) const {
    const double v = me.speed();
    const double look = 2.5 + 0.25 * std::max(v, 0.0);
    const Eigen::Vector2d target = track_.point(me.s() + look, offset_(me.s() + look));
    const Eigen::Vector2d rel = target - Eigen::Vector2d(me.x(), me.y());
    const double alpha = std::atan2(rel.y(), rel.x()) - me.heading();
    const double curvature = 2.0 * std::sin(alpha) / std::max(rel.norm(), 0.5);
    const int n = static_cast<int>(v_.size());
    const int i = static_cast<int>(track_.wrap(me.s() + 1.0) / ds_) % n;
    return {std::clamp(0.6 * (v_[static_cast<size_t>(i)] - v), -1.0, 1.0), std::clamp(curvature * 2.0, -1.0, 1.0)};
  }

 private:
  const Track& track_;
  std::function<double(double)> offset_;
  double ds_ = 1.0;
  std::vector<double> v_;
};

proto::KartResult drive(const Track& track, const std::function<double(double)>& offset, int laps) {
  proto::RaceConfig c;
  c.set_track(track.name());
  c.set_laps(static_cast<uint32_t>(laps));
  c.set_time_limit_s(300);
  auto* k = c.add_karts();
  k->set_id(1);
  k->set_team(1);
  k->set_controller("test");
  sim::RaceSim sim(track, c);
  const PathFollower f(track, offset, c.physics(), c.physics().initial_wear());
  proto::WorldState state;
  while (!sim.over()) {
    sim.fill_state(state);
    sim.set_control(0, f.control(state.karts(0)));
    for (int t = 0; t < 2 && !sim.over(); ++t) sim.step();
  }
  const auto r = sim.results();
  REQUIRE(r.karts_size() == 1);
  return r.karts(0);
}

}  // namespace

TEST_CASE("speed profile: corner cap, acceleration and braking limits, wrap-around") {
  // 100 stations 1 m apart, straight except a corner of radius 4 m at stations 50..54.
  // Cap there with a_lat = 16: sqrt(a_lat / kappa) = sqrt(16 * 4) = 8 m/s.
  std::vector<double> k(100, 0.0), d(100, 1.0);
  for (int i = 50; i < 55; ++i) k[static_cast<size_t>(i)] = 0.25;
  const auto v = speed_profile(k, d, 16.0, 7.0, 16.0, 15.0);
  for (int i = 50; i < 55; ++i) CHECK(v[static_cast<size_t>(i)] == doctest::Approx(8.0));
  // Leaving the corner: v_{55} = sqrt(64 + 2 * 7 * 1) = sqrt(78).
  CHECK(v[55] == doctest::Approx(std::sqrt(78.0)));
  // Braking into it: v_{49} = sqrt(64 + 2 * 16) = sqrt(96).
  CHECK(v[49] == doctest::Approx(std::sqrt(96.0)));
  // Top speed where both limits allow it: (15^2 - 64) / 14 = 11.5 m after the corner.
  CHECK(v[54 + 12] == doctest::Approx(15.0));
  // The acceleration limit wraps across station 0: 8 -> 15 needs 11.5 m, braking from 15 to 8
  // needs (225 - 64) / 32 = 5.03 m, so the whole 0..40 range is at 15.
  CHECK(v[0] == doctest::Approx(15.0));
}

TEST_CASE("committed racing lines: inside the bounds everywhere, consistent with the track") {
  for (const char* name : {"oval", "oval-cw", "oval-large", "oval-large-cw", "complex"}) {
    CAPTURE(name);
    const Track track = Track::load(track_file(name));
    const RacingLine line = load_racing_line(racing_line_path(track_file(name)));
    CHECK(line.track() == track.name());
    CHECK(line.centre_length() == doctest::Approx(track.length()));
    // Bound: width/2 - kart width/2 - margin = 5 - 0.45 - 1 = 3.55 m.
    CHECK(line.bound() == doctest::Approx(3.55));
    double max_off = 0.0;
    for (const auto& st : line.stations()) {
      max_off = std::max(max_off, std::abs(st.offset));
      // The stored point is the centre-line point moved by the offset.
      CHECK((track.point(st.s, st.offset) - Eigen::Vector2d(st.x, st.y)).norm() < 1e-6);
      CHECK(st.speed > 0.0);
      CHECK(st.speed <= 15.0 + 1e-9);
      // The profile respects the lateral limit at wear 0.25 (15.94 m/s^2).
      CHECK(st.speed * st.speed * std::abs(st.curvature) <= 15.94125 * (1 + 1e-9));
    }
    CHECK(max_off <= line.bound() + 1e-9);
    // Between stations too: every 0.1 m the interpolated offset is inside the
    // bound, and the straight chord between two stations (point_at) stays
    // within the bound plus its sagitta (ds^2 / 8r <= 1^2 / (8 * 10) ~ 1.3 cm
    // for the tightest racing-line radius of about 10 m).
    double s_hint = 0.0;
    for (double s = 0.0; s < track.length(); s += 0.1) {
      REQUIRE(std::abs(line.offset_at(s)) <= line.bound() + 1e-9);
      const TrackPoint tp = track.project(line.point_at(s), s_hint);
      s_hint = tp.s;
      REQUIRE(std::abs(tp.offset) <= line.bound() + 0.013);
    }
    // Minimum curvature uses the room: the line is shorter than the centre line
    // and its profile is faster.
    CHECK(line.length() < track.length());
    CHECK(line.lap_time() < line.info().centre_lap_time());
    std::printf("  %-14s racing line %.1f m (centre %.1f m), max |offset| %.2f m, profile lap %.2f s (centre %.2f s)\n",
                name, line.length(), track.length(), max_off, line.lap_time(), line.info().centre_lap_time());
  }
}

TEST_CASE("committed racing lines keep their track's lane-change limit, and not L = 0") {
  // A kart exactly on the line, counted as the referee counts (common/rules.h).
  for (const char* name : {"oval", "oval-cw", "complex"}) {
    CAPTURE(name);
    const Track track = Track::load(track_file(name));
    const RacingLine line = load_racing_line(racing_line_path(track_file(name)));
    CHECK(illegal_changes_per_lap(track, line, track.lane_change_limit()) == 0);
    // The lines change lane on the straights, so L = 0 is broken.
    CHECK(illegal_changes_per_lap(track, line, 0) > 0);
    CHECK(illegal_changes_per_lap(track, line, 0) >= illegal_changes_per_lap(track, line, 1));
  }
}

TEST_CASE("lane_limit_note: said where the line breaks the track's L, silent where it keeps it") {
  const std::string dir = std::string(PITWALL_SOURCE_DIR) + "/tracks/examples/";
  const Track kept = Track::load(dir + "hairpin-490.track");  // L = 3
  CHECK(lane_limit_note(kept, optimise_racing_line(kept)).empty());
  const Track strict = Track::load(dir + "variants/hairpin-490-limit-1.track");  // the same layout, L = 1
  const RacingLine line = optimise_racing_line(strict);
  const int n = illegal_changes_per_lap(strict, line, 1);
  CHECK(n > 0);
  CHECK(lane_limit_note(strict, line).find("L = 1, " + std::to_string(n) + " a lap") != std::string::npos);
}

TEST_CASE("save and load round trip, the optimiser reproduces the committed file") {
  const Track track = Track::load(track_file("oval"));
  const RacingLine fresh = optimise_racing_line(track);
  const std::string path = "test_raceline_oval.raceline";
  save_racing_line(fresh, path);
  const RacingLine back = load_racing_line(path);
  REQUIRE(back.size() == fresh.size());
  for (int i = 0; i < fresh.size(); ++i) {
    CHECK(back.station(i).offset == doctest::Approx(fresh.station(i).offset).epsilon(1e-12));
    CHECK(back.station(i).speed == doctest::Approx(fresh.station(i).speed).epsilon(1e-12));
  }
  CHECK(back.lap_time() == doctest::Approx(fresh.lap_time()));
  const RacingLine committed = load_racing_line(racing_line_path(track_file("oval")));
  REQUIRE(committed.size() == fresh.size());
  for (int i = 0; i < fresh.size(); ++i)
    CHECK(committed.station(i).offset == doctest::Approx(fresh.station(i).offset).epsilon(1e-9));
  std::remove(path.c_str());
}

TEST_CASE("a kart on the racing line laps faster than on the centre line (oval and complex)") {
  for (const char* name : {"oval", "complex"}) {
    CAPTURE(name);
    const Track track = Track::load(track_file(name));
    const RacingLine line = load_racing_line(racing_line_path(track_file(name)));
    const auto centre = drive(
        track, [](double) { return 0.0; }, 2);
    const auto racing = drive(
        track, [&](double s) { return line.offset_at(s); }, 2);
    std::printf("  %-8s 2 laps: racing line %.2f s, centre line %.2f s (%.1f%% faster)\n", name, racing.finish_time(),
                centre.finish_time(), 100.0 * (1.0 - racing.finish_time() / centre.finish_time()));
    CHECK(centre.finished());
    CHECK(racing.finished());
    CHECK(racing.track_limits() == 0);
    CHECK(racing.finish_time() < centre.finish_time());
  }
}
