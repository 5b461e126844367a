// Real-time scheduling of a live race's processes (common/scheduling.h): who
// runs SCHED_FIFO, what the threads they start inherit, and what stays normal.
#include <doctest/doctest.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <thread>

#include "common/scheduling.h"

using namespace pitwall;

namespace {

struct Policy {
  int policy = -1;
  int priority = -1;
};

Policy policy_of_this_thread() {
  Policy p;
  sched_param param{};
  REQUIRE(pthread_getschedparam(pthread_self(), &p.policy, &param) == 0);
  p.priority = param.sched_priority;
  return p;
}

// Runs `body` on a thread of its own, so the test's main thread keeps normal
// scheduling whatever the body does.
template <class F>
void on_own_thread(F body) {
  std::thread(body).join();
}

proto::RaceConfig race(proto::Mode mode, uint32_t priority) {
  proto::RaceConfig c;
  c.set_track("t");
  c.set_mode(mode);
  c.mutable_timing()->set_realtime_priority(priority);
  return c;
}

}  // namespace

TEST_CASE("a lockstep race, or priority 0, keeps normal scheduling") {
  on_own_thread([] {
    CHECK_FALSE(sched::enter_race_priority(race(proto::MODE_LOCKSTEP, 20), "test"));
    CHECK(policy_of_this_thread().policy == SCHED_OTHER);
    CHECK_FALSE(sched::enter_race_priority(race(proto::MODE_REALTIME, 0), "test"));
    CHECK(policy_of_this_thread().policy == SCHED_OTHER);
  });
}

TEST_CASE("a real-time race runs SCHED_FIFO, later threads inherit it, leave_realtime returns to normal") {
  if (geteuid() != 0) {
    MESSAGE("not root: the system may refuse SCHED_FIFO; checking only that a refusal changes nothing");
    on_own_thread([] {
      if (!sched::enter_race_priority(race(proto::MODE_REALTIME, 7), "test"))
        CHECK(policy_of_this_thread().policy == SCHED_OTHER);
    });
    return;
  }
  on_own_thread([] {
    REQUIRE(sched::enter_race_priority(race(proto::MODE_REALTIME, 7), "test"));
    const Policy here = policy_of_this_thread();
    CHECK(here.policy == SCHED_FIFO);
    CHECK(here.priority == 7);
    Policy child, after_leave, grandchild;
    std::thread([&] {
      child = policy_of_this_thread();
      sched::leave_realtime();
      after_leave = policy_of_this_thread();
      std::thread([&] { grandchild = policy_of_this_thread(); }).join();
    }).join();
    CHECK(child.policy == SCHED_FIFO);
    CHECK(child.priority == 7);
    CHECK(after_leave.policy == SCHED_OTHER);
    CHECK(grandchild.policy == SCHED_OTHER);
    CHECK(policy_of_this_thread().policy == SCHED_FIFO);  // leaving is per thread
  });
}

TEST_CASE("leave_realtime on a normal thread changes nothing") {
  on_own_thread([] {
    sched::leave_realtime();
    CHECK(policy_of_this_thread().policy == SCHED_OTHER);
  });
}
