// The agent's two levels: the planner thread and the control thread, the
// mailbox between them, and lockstep determinism whatever the thread timing.
#include <doctest/doctest.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "agents/control_loop.h"
#include "common/config.h"
#include "common/scheduling.h"

using namespace pitwall;

namespace {

// A planner whose plan says which tick it was made from; it sleeps a
// variable time so thread timing changes between runs.
class SlowPlanner : public Planner {
 public:
  explicit SlowPlanner(int sleep_ms) : sleep_ms_(sleep_ms) {}
  proto::Plan plan(const proto::WorldState& s) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_ * static_cast<int>(s.tick() % 3)));
    proto::Plan p;
    p.add_waypoints()->set_speed(static_cast<double>(s.tick()));
    return p;
  }
  int sleep_ms_;
};

// The tracker reports the source tick of the plan in force as its throttle.
class EchoTracker : public Tracker {
 public:
  Controls control(const proto::WorldState&, const proto::Plan* plan) override {
    return Controls{plan ? plan->waypoints(0).speed() / 1000.0 : -1.0, 0.0};
  }
};

proto::RaceConfig config(proto::Mode mode, double planner_hz) {
  proto::RaceConfig c;
  c.set_track("t");
  c.set_mode(mode);
  c.mutable_timing()->set_planner_hz(planner_hz);
  auto* k = c.add_karts();
  k->set_id(7);
  k->set_team(1);
  k->set_controller("test");
  return c;
}

std::vector<double> run(int sleep_ms) {
  Controller c;
  c.planner = std::make_unique<SlowPlanner>(sleep_ms);
  c.tracker = std::make_unique<EchoTracker>();
  ControlLoop loop(std::move(c), config(proto::MODE_LOCKSTEP, 10.0), 0, nullptr);  // P = 10 ticks
  std::vector<double> out;
  proto::WorldState s;
  for (uint64_t tick = 0; tick <= 60; tick += 2) {
    s.set_tick(tick);
    out.push_back(loop.on_state(s).throttle);
  }
  return out;
}

}  // namespace

TEST_CASE("plan schedule: plans from ticks 0, P, 2P come into force one period later") {
  const auto c = config(proto::MODE_LOCKSTEP, 1.0);  // 100 Hz physics, 1 Hz planner
  const auto sched = PlanSchedule::from_config(c);
  CHECK(sched.period == 100);
  CHECK(sched.is_request(0));
  CHECK_FALSE(sched.is_request(50));
  CHECK(sched.source_in_force(0) == -100);  // nothing yet
  CHECK(sched.source_in_force(99) == -100);
  CHECK(sched.source_in_force(100) == 0);
  CHECK(sched.source_in_force(250) == 100);
  // A planner rate that is not a whole number of state periods is rounded.
  CHECK(PlanSchedule::from_config(config(proto::MODE_LOCKSTEP, 30.0)).period == 4);  // 3.33 ticks -> 2 states
}

TEST_CASE("lockstep: the plan in force at every tick does not depend on planner timing") {
  const auto fast = run(0), slow = run(7);
  CHECK(fast == slow);
  // Ticks 0..8: no plan; 10..18: plan from 0; 20..28: from 10; ...
  CHECK(fast[0] == -1.0);
  CHECK(fast[4] == -1.0);                     // tick 8
  CHECK(fast[5] == 0.0);                      // tick 10: plan from tick 0
  CHECK(fast[10] == doctest::Approx(0.010));  // tick 20: plan from tick 10
  CHECK(fast[30] == doctest::Approx(0.050));  // tick 60: plan from tick 50
}

TEST_CASE("real time: control never waits for a slow planner") {
  Controller c;
  c.planner = std::make_unique<SlowPlanner>(100);  // 0, 100 or 200 ms per plan
  c.tracker = std::make_unique<EchoTracker>();
  ControlLoop loop(std::move(c), config(proto::MODE_REALTIME, 50.0), 0, nullptr);
  proto::WorldState s;
  const auto start = std::chrono::steady_clock::now();
  double worst = 0;
  for (uint64_t tick = 1; tick <= 200; ++tick) {
    s.set_tick(tick);
    const auto t0 = std::chrono::steady_clock::now();
    loop.on_state(s);
    worst = std::max(worst, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  // 200 control calls over ~0.2+ s while single plans take up to 0.2 s: each
  // control call is far shorter than one plan.
  CHECK(worst < 0.05);
  CHECK(loop.plans_made() >= 1);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(5));
}

// A planner that notes the scheduling policy of the thread it runs on.
class PolicyPlanner : public Planner {
 public:
  proto::Plan plan(const proto::WorldState&) override {
    int policy = -1;
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
    policy_ = policy;
    return proto::Plan{};
  }
  std::atomic<int> policy_{-1};
};

TEST_CASE("real time: under SCHED_FIFO the planner thread runs normal scheduling") {
  if (geteuid() != 0) {
    MESSAGE("not root: SCHED_FIFO may be refused; skipped");
    return;
  }
  std::thread([] {
    auto config_rt = config(proto::MODE_REALTIME, 50.0);
    config_rt.mutable_timing()->set_realtime_priority(5);
    REQUIRE(sched::enter_race_priority(config_rt, "test"));  // as pitwall-agent's main does
    auto planner = std::make_unique<PolicyPlanner>();
    const PolicyPlanner& seen = *planner;
    Controller c;
    c.planner = std::move(planner);
    c.tracker = std::make_unique<EchoTracker>();
    ControlLoop loop(std::move(c), config_rt, 0, nullptr);
    proto::WorldState s;
    s.set_tick(1);
    loop.on_state(s);
    for (int i = 0; i < 500 && seen.policy_ < 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    CHECK(seen.policy_ == SCHED_OTHER);
    int policy = -1;
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
    CHECK(policy == SCHED_FIFO);  // the control path keeps its priority
  }).join();
}

TEST_CASE("mailbox: readers get the newest value, waiting for a newer one") {
  Mailbox<int> box;
  CHECK(box.latest() == nullptr);
  CHECK(box.post(1) == 1);
  CHECK(box.post(2) == 2);
  CHECK(*box.latest() == 2);
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    box.post(3);
  });
  uint64_t version = 0;
  auto v = box.wait_newer(2, std::chrono::seconds(5), &version);
  writer.join();
  REQUIRE(v);
  CHECK(*v == 3);
  CHECK(version == 3);
  CHECK(box.wait_newer(3, std::chrono::milliseconds(10)) == nullptr);  // timeout
}

TEST_CASE("registry: controllers by name, unknown names list the known ones, unknown params fail") {
  const Track track = Track::load(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  auto c = config(proto::MODE_LOCKSTEP, 1.0);
  c.mutable_karts(0)->set_controller("lane-follower");
  Controller made = make_controller(track, c, 0);
  CHECK(made.tracker != nullptr);
  CHECK(made.planner == nullptr);
  c.mutable_karts(0)->set_controller("no-such");
  CHECK_THROWS_WITH_AS(make_controller(track, c, 0), doctest::Contains("unknown controller 'no-such' (known: "),
                       ConfigError);
  try {
    make_controller(track, c, 0);
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("lane-follower") != std::string::npos);
  }
  c.mutable_karts(0)->set_controller("lane-follower");
  c.mutable_karts(0)->mutable_params()->insert(
      {std::string("lookahead"), std::string("3")});  // the real key is lookahead_base
  CHECK_THROWS_WITH_AS(make_controller(track, c, 0), doctest::Contains("unknown parameter(s): lookahead"), ConfigError);
}
