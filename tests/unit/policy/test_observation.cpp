// The MARL observation: sizes, rays against walls and karts, own and relative
// values, against hand-computed geometry on the paper's oval.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "agents/policy/observation.h"

using namespace pitwall;

namespace {

// The oval: first straight 60 m heading east from (0, 0), width 10, lanes at
// -3.5, -1.25, 1.25, 3.5 (positive = left = north on this straight).
Track oval() { return Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track"); }

proto::RaceConfig config(int karts) {
  proto::RaceConfig c;
  c.set_track("oval");
  c.set_laps(4);
  for (int i = 0; i < karts; ++i) {
    auto* k = c.add_karts();
    k->set_id(static_cast<uint32_t>(i + 1));
    k->set_team(static_cast<uint32_t>(i % 2 + 1));
    k->set_controller("x");
  }
  return c;
}

proto::KartState* kart(proto::WorldState& w, uint32_t id, uint32_t team, const Track& t, double s, double offset) {
  auto* k = w.add_karts();
  k->set_kart(id);
  k->set_team(team);
  const Eigen::Vector2d p = t.point(s, offset);
  k->set_x(p.x());
  k->set_y(p.y());
  k->set_heading(t.heading(s));
  k->set_s(s);
  k->set_offset(offset);
  k->set_checkpoint(static_cast<uint32_t>(t.checkpoint_at(s)));
  k->set_on_straight(true);
  return k;
}

}  // namespace

TEST_CASE("a 2v2 frame has the paper's 78 values") {
  CHECK(frame_size(ObservationSpec{}, 4) == 78);  // 8 + 3 x 12 + 5 x 5 + 9
  CHECK(frame_size(ObservationSpec{}, 1) == 42);  // 8 + 25 + 9
}

TEST_CASE("rays: walls at hand-computed distances, karts negative, nothing = 1") {
  const Track t = oval();
  proto::WorldState w;
  kart(w, 1, 1, t, 10.0, 0.0);  // on the centre line, 10 m into the 60 m straight, heading east
  bool hit = false;
  const Eigen::Vector2d o(w.karts(0).x(), w.karts(0).y());
  // Left (north) wall 5 m away; right wall too.
  CHECK(cast_ray(t, w, 0, o, std::numbers::pi / 2, 20.0, 2.0, 0.9, hit) == doctest::Approx(5.0).epsilon(1e-3));
  CHECK_FALSE(hit);
  CHECK(cast_ray(t, w, 0, o, -std::numbers::pi / 2, 20.0, 2.0, 0.9, hit) == doctest::Approx(5.0).epsilon(1e-3));
  // 30 degrees left: 5 / sin(30) = 10 m.
  CHECK(cast_ray(t, w, 0, o, std::numbers::pi / 6, 20.0, 2.0, 0.9, hit) == doctest::Approx(10.0).epsilon(1e-3));
  // Straight ahead: 20 m of straight left -> nothing within range.
  CHECK(cast_ray(t, w, 0, o, 0.0, 20.0, 2.0, 0.9, hit) == doctest::Approx(20.0));
  // A kart 8 m ahead on the same line: its rear face at 8 - 1 = 7 m.
  kart(w, 2, 2, t, 18.0, 0.0);
  CHECK(cast_ray(t, w, 0, o, 0.0, 20.0, 2.0, 0.9, hit) == doctest::Approx(7.0));
  CHECK(hit);
  // Observation rays: index 0 is straight ahead (kart: -7/20), index 7 is +90 (wall: 5/20).
  std::vector<float> obs(static_cast<size_t>(frame_size(ObservationSpec{}, 2)));
  observe(t, config(2), w, 0, {}, ObservationSpec{}, obs.data());
  const size_t rays = obs.size() - 9;
  CHECK(obs[rays + 0] == doctest::Approx(-0.35));
  CHECK(obs[rays + 7] == doctest::Approx(0.25).epsilon(1e-3));
  CHECK(obs[rays + 1] == doctest::Approx(0.5).epsilon(1e-3));  // +30 deg: 10 m
}

TEST_CASE("own, other-kart and target values") {
  const Track t = oval();
  proto::WorldState w;
  auto* me = kart(w, 1, 1, t, 10.0, 1.25);
  me->set_speed(7.5);
  me->set_throttle(0.3);
  me->set_lane(2);
  me->set_lane_changes(1);
  me->set_passed(24);  // one lap of 4
  me->set_wear(0.4);
  auto* other = kart(w, 2, 2, t, 14.0, -1.75);  // 4 m ahead, 3 m to the right
  other->set_speed(15);
  std::vector<float> o(static_cast<size_t>(frame_size(ObservationSpec{}, 2)));
  // Target at the next checkpoint (s = 20): lane offset 3.5, 12 m/s.
  observe(t, config(2), w, 0, {Target{3.5, 12.0}}, ObservationSpec{}, o.data());
  CHECK(o[0] == doctest::Approx(0.5));          // 7.5 / 15
  CHECK(o[1] == 1.0f);                          // throttle on
  CHECK(o[2] == doctest::Approx(2.0 / 3.0));    // lane 2 of 0..3
  CHECK(o[3] == doctest::Approx(1.0 / 3.0));    // 1 change of L = 3
  CHECK(o[4] == 1.0f);                          // racing
  CHECK(o[5] == doctest::Approx(24.0 / 96.0));  // 24 of 4 x 24 checkpoints
  CHECK(o[6] == 1.0f);
  CHECK(o[7] == doctest::Approx(0.4));
  // The other kart: its own 8, then distance 5 m (3-4-5), x = 4 m ahead, y = -3 m (right).
  CHECK(o[8] == doctest::Approx(1.0));  // 15 / 15
  CHECK(o[16] == doctest::Approx(5.0 / 20.0));
  CHECK(o[17] == doctest::Approx(4.0 / 20.0));
  CHECK(o[18] == doctest::Approx(-3.0 / 20.0));
  CHECK(o[19] == doctest::Approx(0.0));  // same heading
  // First target: checkpoint 2 at s = 20, offset 3.5: 10 m ahead, 2.25 m left of the ego.
  CHECK(o[20] == doctest::Approx(10.0 / 20.0));
  CHECK(o[21] == doctest::Approx(2.25 / 20.0));
  CHECK(o[22] == doctest::Approx(std::hypot(10.0, 2.25) / 20.0));
  CHECK(o[23] == doctest::Approx(12.0 / 15.0));
  CHECK(o[24] == 1.0f);
}

TEST_CASE("kart_range: a kart farther away reads as absent, a nearer one as before") {
  const Track t = oval();
  proto::WorldState w;
  kart(w, 1, 1, t, 10.0, 0.0);
  kart(w, 2, 2, t, 14.0, -3.0);  // 5 m away
  kart(w, 3, 1, t, 35.0, 0.0);   // 25 m ahead: the teammate, first slot
  ObservationSpec spec;
  std::vector<float> all(static_cast<size_t>(frame_size(spec, 3))), near(all.size());
  observe(t, config(3), w, 0, {}, spec, all.data());
  spec.kart_range = 20.0;
  observe(t, config(3), w, 0, {}, spec, near.data());
  CHECK(all[8 + 4] == 1.0f);                                                 // the teammate is racing...
  CHECK(all[8 + 8] == doctest::Approx(25.0 / 20.0));                         // ...25 m away
  for (int v = 8; v < 20; ++v) CHECK(near[static_cast<size_t>(v)] == 0.0f);  // out of range: absent
  for (size_t v = 20; v < near.size(); ++v) CHECK(near[v] == all[v]);        // the opponent 5 m away, targets, rays
  CHECK(near[20 + 8] == doctest::Approx(5.0 / 20.0));
}

TEST_CASE("frame stack: newest first, the first frame fills the stack") {
  FrameStack fs(2, 3);
  const float a[2] = {1, 2}, b[2] = {3, 4};
  fs.push(a);
  CHECK(fs.stacked()(0) == 1);
  CHECK(fs.stacked()(4) == 1);  // repeated into the older slots
  fs.push(b);
  CHECK(fs.stacked()(0) == 3);
  CHECK(fs.stacked()(1) == 4);
  CHECK(fs.stacked()(2) == 1);
  CHECK(fs.stacked()(4) == 1);
}
