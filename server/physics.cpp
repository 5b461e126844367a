// Box2D kart physics.
//
// Model
// -----
// Box2D 2.4.1 (classic C++ API), top-down: gravity zero, no damping, sleeping
// disabled, 8 velocity / 3 position iterations, continuous collision on (so a
// dynamic kart cannot tunnel through a static wall at any speed; kart-kart
// contacts are discrete, relative travel <= 0.3 m per 0.01 s step at top speed
// against a 0.9 m wide body).
//
// Walls: one static body with one b2ChainShape loop (CreateLoop) per wall
// polyline. Box2D 2.4 chains are ONE-SIDED: only shapes whose centroid is to
// the right of an edge collide with it. The side is chosen by the even-odd
// rule, whatever the winding of the input: a loop nested in an even number of
// the other loops (an outer boundary) is solid towards its inside, a loop
// nested in an odd number (an island, e.g. a track's inner wall) towards its
// outside. So the drivable region is "inside an odd number of loops" (between
// a track's outer and inner wall; inside a single arena loop); a kart placed
// outside it would not collide with the walls. (Adding each loop in both
// windings would make walls two-sided but costs ~50% more per step: every
// kart-edge pair also runs a time-of-impact query.)
// Consecutive points closer than 1 cm are merged (Box2D requires distinct
// vertices). Chains keep Box2D's 1 cm skin (b2_polygonRadius), so a kart
// rests about 0.5 cm inside the wall line.
//
// Karts: one dynamic box body each. The polygon is shrunk by Box2D's polygon
// skin (1 cm) so that the collision outline (core + skin) is exactly
// length x width (with 1 cm rounded corners). Mass data is set explicitly:
// mass = params.mass, I = m (L^2 + W^2) / 12. Friction params.wall_friction
// (Box2D mixes sqrt(fa fb), the wall chain uses the same value, so kart-wall
// and kart-kart friction are both wall_friction), restitution
// params.restitution (Box2D mixes max; default restitution threshold 1 m/s).
//
// Each step(dt), for each active kart, before b2World::Step, with forward axis
// f = (cos h, sin h), left axis n = (-sin h, cos h), v = vel.f, vl = vel.n:
//  * Longitudinal (throttle t, clamped to [-1, 1]), new forward speed v':
//      |t| < 0.01            coast: v moves towards 0 by coast_decel dt (never crosses 0)
//      t > 0, v >= 0         v' = min(v + t max_accel dt, top_speed)
//      t < 0, v > 0          brake: v' = max(v - |t| max_brake dt, 0)
//      t < 0, v <= 0         reverse: v' = max(v - |t| max_accel dt, -reverse_speed)
//      t > 0, v < 0          pedal against the motion brakes too (symmetric):
//                            v' = min(v + t max_brake dt, 0)
//    If the kart was pushed beyond top_speed / reverse_speed, driving in that
//    direction does not add speed; it decays at coast_decel to the limit.
//    The change is applied as a velocity change along f (equivalent to the
//    impulse m (v' - v) f), so collision impulses still act through Box2D.
//  * Tyres: lateral grip cancels vl with an impulse -m vl clamped to
//    m a_lat dt, a_lat = lateral_limit(wear) (friction circle simplified to
//    the lateral axis): vl' = vl - clamp(vl, -a_lat dt, a_lat dt). When the
//    demand exceeds the grip the kart slides outward.
//  * Steering: curvature k = steer / min_turn_radius, commanded yaw rate
//    w = v' k (reversing turns the other way through the sign of v'; no
//    motion, no turning). The yaw rate is capped so that |v' w| <= a_lat
//    (cap factor 1.0): the heading cannot rotate faster than the tyres can
//    turn the velocity, so at speed the kart runs wide (understeer: radius
//    v^2 / a_lat instead of min_turn_radius) rather than spinning. The body's
//    angular velocity is set to w each step (collision-induced spin lasts for
//    the step in which it happens).
//  * After the step: S += |yaw rate| dt (the body's angular velocity after
//    the step, i.e. the rotation actually integrated); wear =
//    wear_from_yaw_integral(S); the new a_lat applies from the next step.
//  * Body angles are re-wrapped into [-pi, pi] when they exceed 2 pi in
//    magnitude, to keep float precision over long races; state().heading is
//    always in [-pi, pi].
//
// Tyre formulas: factor = max(1, 4 exp(-S / wear_yaw_scale)),
// wear = (4 - factor) / 3, inverse S = scale ln(4 / (4 - 3 wear)) (wear 0.25
// -> S = 200 ln(4 / 3.25) = 41.53 rad at the default scale);
// a_lat = ((1 - wear)(max_g - min_g) + min_g) 9.81.
//
// Contacts: kart_contacts()/wall_contacts() report every pair that touched
// (skins overlapping) during the last step: (a) contacts solved by the step,
// recorded by a b2ContactListener::PostSolve, which includes impacts found by
// the continuous solver that have already bounced apart by the end of the
// step (restitution 0.1 at 15 m/s separates a kart from a wall within the
// impact step, so "touching at the end" alone would miss such hits), and (b)
// contacts touching at the end-of-step transforms: every contact of the
// world's list whose fixture AABBs overlap is re-evaluated with
// b2Contact::Evaluate (b2Contact::IsTouching reflects the start of the step).
// Outputs are sorted and unique (flags per kart / per pair, listed in index
// order).
//
// gap(): b2Distance between the two kart polygons with radii, i.e. the
// distance between the length x width outlines (0 when touching).
//
// Determinism: no unordered containers; karts processed in index order;
// Box2D is deterministic on one binary. No heap allocation per step once the
// contact vectors are reserved (done in add_kart) and Box2D's pools are warm
// (checked with a malloc counter: 0 in 20000 steady-state steps).
//
// Cost, 4 karts in two 200-vertex loops: ~50k instructions per step (callgrind)
// against ~47k for a bare Box2D loop of the same scene; most of it is
// Box2D's time-of-impact queries of karts near walls.

#include "server/physics.h"

#include <box2d/b2_distance.h>
#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace pitwall::sim {

namespace {

constexpr double kGravity = 9.81;
constexpr double kPedalDeadband = 0.01;
constexpr int32 kVelocityIterations = 8;
constexpr int32 kPositionIterations = 3;
constexpr double kMinVertexSpacing = 0.01;  // m
constexpr double kTwoPi = 2.0 * std::numbers::pi;

double clamp_unit(double x) {
  if (!std::isfinite(x)) return 0.0;
  return std::clamp(x, -1.0, 1.0);
}

double toward_zero(double v, double dv) { return v > 0.0 ? std::max(0.0, v - dv) : std::min(0.0, v + dv); }

// New forward speed after one step of the longitudinal model (see the header comment).
double longitudinal(const proto::Physics& p, double v, double t, double dt) {
  const double top = p.top_speed();
  const double rev = p.reverse_speed();
  if (std::abs(t) < kPedalDeadband) return toward_zero(v, p.coast_decel() * dt);
  if (t > 0.0) {
    if (v < 0.0) return std::min(0.0, v + t * p.max_brake() * dt);
    if (v > top) return std::max(top, v - p.coast_decel() * dt);
    return std::min(top, v + t * p.max_accel() * dt);
  }
  const double a = -t;
  if (v > 0.0) return std::max(0.0, v - a * p.max_brake() * dt);
  if (v < -rev) return std::min(-rev, v + p.coast_decel() * dt);
  return std::max(-rev, v - a * p.max_accel() * dt);
}

// Shoelace: positive for a counter-clockwise loop.
double signed_area(const std::vector<Eigen::Vector2d>& loop) {
  double a = 0.0;
  for (size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    a += loop[j].x() * loop[i].y() - loop[i].x() * loop[j].y();
  }
  return a / 2.0;
}

// Even-odd crossing test.
bool inside(const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& q) {
  bool in = false;
  for (size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++) {
    const Eigen::Vector2d& a = loop[i];
    const Eigen::Vector2d& b = loop[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) && q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

void validate(const proto::Physics& p) {
  const double skin = 2.0 * b2_polygonRadius;
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("PhysicsWorld: invalid parameter: ") + what);
  };
  require(p.mass() > 0.0, "mass > 0");
  require(p.length() > skin && p.width() > skin, "length, width > 2 cm");
  require(p.min_turn_radius() > 0.0, "min_turn_radius > 0");
  require(p.wear_yaw_scale() > 0.0, "wear_yaw_scale > 0");
  require(p.top_speed() >= 0.0 && p.reverse_speed() >= 0.0, "top_speed, reverse_speed >= 0");
  require(p.max_accel() >= 0.0 && p.max_brake() >= 0.0 && p.coast_decel() >= 0.0, "accelerations >= 0");
  require(p.max_g() >= 0.0 && p.min_g() >= 0.0, "max_g, min_g >= 0");
}

// The wall loops without non-distinct consecutive points and a repeated
// closing point; a non-finite vertex or a loop of fewer than 3 distinct
// points is an error.
std::vector<std::vector<Eigen::Vector2d>> clean_loops(const std::vector<std::vector<Eigen::Vector2d>>& wall_loops) {
  std::vector<std::vector<Eigen::Vector2d>> loops;
  loops.reserve(wall_loops.size());
  for (const auto& loop : wall_loops) {
    std::vector<Eigen::Vector2d> pts;
    pts.reserve(loop.size());
    for (const auto& q : loop) {
      if (!q.allFinite()) throw std::invalid_argument("PhysicsWorld: non-finite wall vertex");
      if (!pts.empty() && (q - pts.back()).norm() < kMinVertexSpacing) continue;
      pts.push_back(q);
    }
    while (pts.size() > 1 && (pts.front() - pts.back()).norm() < kMinVertexSpacing) pts.pop_back();
    if (pts.size() < 3) throw std::invalid_argument("PhysicsWorld: wall loop with fewer than 3 distinct points");
    loops.push_back(std::move(pts));
  }
  return loops;
}

}  // namespace

double wear_from_yaw_integral(const proto::Physics& p, double yaw_integral) {
  if (!(yaw_integral > 0.0)) return 0.0;
  const double factor = std::max(1.0, 4.0 * std::exp(-yaw_integral / p.wear_yaw_scale()));
  return (4.0 - factor) / 3.0;
}

double yaw_integral_for_wear(const proto::Physics& p, double wear) {
  if (!(wear > 0.0)) return 0.0;
  wear = std::min(wear, 1.0);
  return p.wear_yaw_scale() * std::log(4.0 / (4.0 - 3.0 * wear));
}

double lateral_limit(const proto::Physics& p, double wear) {
  wear = std::isfinite(wear) ? std::clamp(wear, 0.0, 1.0) : 1.0;
  return ((1.0 - wear) * (p.max_g() - p.min_g()) + p.min_g()) * kGravity;
}

struct PhysicsWorld::Impl : public b2ContactListener {
  struct Kart {
    b2Body* body = nullptr;
    Controls cmd;
    double yaw_integral = 0.0;
    double wear = 0.0;
    double lat_limit = 0.0;
    bool active = true;
  };

  explicit Impl(const proto::Physics& params) : p(params), world(b2Vec2(0.0f, 0.0f)) { world.SetContactListener(this); }

  // Called by b2World::Step for every contact that was solved in this step, including
  // impacts found by the continuous (time of impact) solver that may have bounced apart by
  // the end of the step.
  void PostSolve(b2Contact* contact, const b2ContactImpulse* /*impulse*/) override { note(contact); }

  void note(b2Contact* c) {
    const int ia = static_cast<int>(c->GetFixtureA()->GetUserData().pointer) - 1;  // -1: wall
    const int ib = static_cast<int>(c->GetFixtureB()->GetUserData().pointer) - 1;
    if (ia < 0 && ib < 0) return;
    if (ia < 0) {
      wall_flag[static_cast<size_t>(ib)] = 1;
    } else if (ib < 0) {
      wall_flag[static_cast<size_t>(ia)] = 1;
    } else {
      pair_flag[static_cast<size_t>(std::min(ia, ib)) * karts.size() + static_cast<size_t>(std::max(ia, ib))] = 1;
    }
  }

  Kart& kart(int i) {
    if (i < 0 || i >= static_cast<int>(karts.size())) throw std::out_of_range("PhysicsWorld: kart index");
    return karts[static_cast<size_t>(i)];
  }
  const Kart& kart(int i) const {
    if (i < 0 || i >= static_cast<int>(karts.size())) throw std::out_of_range("PhysicsWorld: kart index");
    return karts[static_cast<size_t>(i)];
  }

  void drive(Kart& k, double dt) {
    b2Body* body = k.body;
    const b2Transform& xf = body->GetTransform();
    const double c = xf.q.c;
    const double s = xf.q.s;
    const b2Vec2 vel = body->GetLinearVelocity();
    const double v = vel.x * c + vel.y * s;
    const double vl = -vel.x * s + vel.y * c;

    const double v_new = longitudinal(p, v, k.cmd.throttle, dt);
    const double a_lat = k.lat_limit;
    const double dvl_max = a_lat * dt;
    const double vl_new = vl - std::clamp(vl, -dvl_max, dvl_max);

    double omega = v_new * k.cmd.steer / p.min_turn_radius();
    const double speed = std::abs(v_new);
    if (speed * std::abs(omega) > a_lat) omega = std::copysign(a_lat / speed, omega);

    body->SetLinearVelocity(
        b2Vec2(static_cast<float>(v_new * c - vl_new * s), static_cast<float>(v_new * s + vl_new * c)));
    body->SetAngularVelocity(static_cast<float>(omega));
  }

  void after_step(Kart& k, double dt) {
    b2Body* body = k.body;
    k.yaw_integral += std::abs(static_cast<double>(body->GetAngularVelocity())) * dt;
    k.wear = wear_from_yaw_integral(p, k.yaw_integral);
    k.lat_limit = lateral_limit(p, k.wear);
    const float angle = body->GetAngle();
    if (std::abs(angle) > static_cast<float>(kTwoPi)) {
      body->SetTransform(body->GetPosition(), static_cast<float>(std::remainder(static_cast<double>(angle), kTwoPi)));
    }
  }

  void clear_contacts() {
    kart_contacts.clear();
    wall_contacts.clear();
    std::fill(wall_flag.begin(), wall_flag.end(), uint8_t{0});
    std::fill(pair_flag.begin(), pair_flag.end(), uint8_t{0});
  }

  // After the step: add the contacts touching at the end-of-step transforms, then list the
  // flags in index order (sorted, unique).
  void collect_contacts() {
    b2Manifold manifold;
    for (b2Contact* c = world.GetContactList(); c != nullptr; c = c->GetNext()) {
      b2Fixture* fa = c->GetFixtureA();
      b2Fixture* fb = c->GetFixtureB();
      const int ia = static_cast<int>(fa->GetUserData().pointer) - 1;  // -1: wall
      const int ib = static_cast<int>(fb->GetUserData().pointer) - 1;
      if (ia < 0 && ib < 0) continue;
      if (ia < 0 && wall_flag[static_cast<size_t>(ib)]) continue;
      if (ib < 0 && wall_flag[static_cast<size_t>(ia)]) continue;
      if (ia >= 0 && ib >= 0 &&
          pair_flag[static_cast<size_t>(std::min(ia, ib)) * karts.size() + static_cast<size_t>(std::max(ia, ib))])
        continue;
      if (!b2TestOverlap(fa->GetAABB(c->GetChildIndexA()), fb->GetAABB(c->GetChildIndexB()))) continue;
      c->Evaluate(&manifold, fa->GetBody()->GetTransform(), fb->GetBody()->GetTransform());
      if (manifold.pointCount > 0) note(c);
    }
    const size_t n = karts.size();
    for (size_t i = 0; i < n; ++i) {
      if (wall_flag[i]) wall_contacts.push_back(static_cast<int>(i));
      for (size_t j = i + 1; j < n; ++j) {
        if (pair_flag[i * n + j]) kart_contacts.emplace_back(static_cast<int>(i), static_cast<int>(j));
      }
    }
  }

  proto::Physics p;
  b2World world;
  b2Body* walls = nullptr;
  std::vector<Kart> karts;
  std::vector<std::pair<int, int>> kart_contacts;
  std::vector<int> wall_contacts;
  std::vector<uint8_t> wall_flag;  // per kart: touching a wall in this step
  std::vector<uint8_t> pair_flag;  // n x n, [a * n + b] for a < b: karts a and b touching
};

PhysicsWorld::PhysicsWorld(const proto::Physics& params, const std::vector<std::vector<Eigen::Vector2d>>& wall_loops)
    : impl_(std::make_unique<Impl>(params)) {
  validate(params);
  b2World& world = impl_->world;
  world.SetAllowSleeping(false);
  world.SetContinuousPhysics(true);

  b2BodyDef bd;
  bd.type = b2_staticBody;
  impl_->walls = world.CreateBody(&bd);

  const auto loops = clean_loops(wall_loops);
  std::vector<b2Vec2> verts;
  for (size_t i = 0; i < loops.size(); ++i) {
    // Even-odd rule: the drivable side of a loop nested in an even number of other loops
    // (an outer boundary) is its inside, of a loop nested in an odd number (an island) its
    // outside. Box2D chains collide on the right of their edges, so wind outer boundaries
    // clockwise and islands counter-clockwise.
    int depth = 0;
    for (size_t j = 0; j < loops.size(); ++j) {
      if (j != i && inside(loops[j], loops[i].front())) ++depth;
    }
    const bool want_ccw = depth % 2 == 1;
    verts.clear();
    for (const auto& q : loops[i]) verts.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
    if ((signed_area(loops[i]) > 0.0) != want_ccw) std::reverse(verts.begin(), verts.end());
    b2ChainShape chain;
    chain.CreateLoop(verts.data(), static_cast<int32>(verts.size()));
    b2FixtureDef fd;
    fd.shape = &chain;
    fd.friction = static_cast<float>(params.wall_friction());
    fd.restitution = static_cast<float>(params.restitution());
    fd.userData.pointer = 0;
    impl_->walls->CreateFixture(&fd);
  }
}

PhysicsWorld::~PhysicsWorld() = default;

int PhysicsWorld::add_kart(const Eigen::Vector2d& position, double heading, double initial_wear) {
  const proto::Physics& p = impl_->p;
  const int index = static_cast<int>(impl_->karts.size());

  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position.Set(static_cast<float>(position.x()), static_cast<float>(position.y()));
  bd.angle = static_cast<float>(std::remainder(heading, kTwoPi));
  bd.allowSleep = false;
  bd.bullet = false;
  bd.linearDamping = 0.0f;
  bd.angularDamping = 0.0f;
  b2Body* body = impl_->world.CreateBody(&bd);

  const float skin = b2_polygonRadius;
  b2PolygonShape box;
  box.SetAsBox(static_cast<float>(p.length() / 2) - skin, static_cast<float>(p.width() / 2) - skin);
  b2FixtureDef fd;
  fd.shape = &box;
  fd.density = static_cast<float>(p.mass() / (p.length() * p.width()));
  fd.friction = static_cast<float>(p.wall_friction());
  fd.restitution = static_cast<float>(p.restitution());
  fd.userData.pointer = static_cast<uintptr_t>(index) + 1;
  body->CreateFixture(&fd);
  b2MassData md;
  md.mass = static_cast<float>(p.mass());
  md.center.SetZero();
  md.I = static_cast<float>(p.mass() * (p.length() * p.length() + p.width() * p.width()) / 12.0);
  body->SetMassData(&md);

  Impl::Kart k;
  k.body = body;
  k.yaw_integral = yaw_integral_for_wear(p, initial_wear);
  k.wear = wear_from_yaw_integral(p, k.yaw_integral);
  k.lat_limit = lateral_limit(p, k.wear);
  impl_->karts.push_back(k);

  const size_t n = impl_->karts.size();
  impl_->kart_contacts.reserve(n * (n - 1) / 2);
  impl_->wall_contacts.reserve(n);
  impl_->wall_flag.assign(n, 0);
  impl_->pair_flag.assign(n * n, 0);
  impl_->kart_contacts.clear();
  impl_->wall_contacts.clear();
  return index;
}

int PhysicsWorld::num_karts() const { return static_cast<int>(impl_->karts.size()); }

void PhysicsWorld::set_command(int kart, const Controls& cmd) {
  Impl::Kart& k = impl_->kart(kart);
  k.cmd.throttle = clamp_unit(cmd.throttle);
  k.cmd.steer = clamp_unit(cmd.steer);
}

void PhysicsWorld::set_active(int kart, bool active) {
  Impl::Kart& k = impl_->kart(kart);
  if (k.active == active) return;
  k.active = active;
  k.body->SetEnabled(active);
}

void PhysicsWorld::step(double dt) {
  if (!(dt > 0.0)) return;
  for (auto& k : impl_->karts) {
    if (k.active) impl_->drive(k, dt);
  }
  impl_->clear_contacts();
  impl_->world.Step(static_cast<float>(dt), kVelocityIterations, kPositionIterations);
  for (auto& k : impl_->karts) {
    if (k.active) impl_->after_step(k, dt);
  }
  impl_->collect_contacts();
}

KartDynamics PhysicsWorld::state(int kart) const {
  const Impl::Kart& k = impl_->kart(kart);
  const b2Body* body = k.body;
  const b2Transform& xf = body->GetTransform();
  const double c = xf.q.c;
  const double s = xf.q.s;
  const b2Vec2 vel = body->GetLinearVelocity();
  KartDynamics d;
  d.position = Eigen::Vector2d(xf.p.x, xf.p.y);
  d.heading = std::remainder(static_cast<double>(body->GetAngle()), kTwoPi);
  d.speed = vel.x * c + vel.y * s;
  d.lateral_speed = -vel.x * s + vel.y * c;
  d.yaw_rate = body->GetAngularVelocity();
  d.wear = k.wear;
  d.lateral_limit = k.lat_limit;
  d.yaw_integral = k.yaw_integral;
  return d;
}

double PhysicsWorld::gap(int a, int b) const {
  const Impl::Kart& ka = impl_->kart(a);
  const Impl::Kart& kb = impl_->kart(b);
  if (a == b) return 0.0;
  b2DistanceInput in;
  in.proxyA.Set(ka.body->GetFixtureList()->GetShape(), 0);
  in.proxyB.Set(kb.body->GetFixtureList()->GetShape(), 0);
  in.transformA = ka.body->GetTransform();
  in.transformB = kb.body->GetTransform();
  in.useRadii = true;
  b2SimplexCache cache;
  cache.count = 0;
  b2DistanceOutput out;
  b2Distance(&out, &cache, &in);
  return out.distance;
}

const std::vector<std::pair<int, int>>& PhysicsWorld::kart_contacts() const { return impl_->kart_contacts; }
const std::vector<int>& PhysicsWorld::wall_contacts() const { return impl_->wall_contacts; }
const proto::Physics& PhysicsWorld::params() const { return impl_->p; }

}  // namespace pitwall::sim
