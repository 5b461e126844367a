// The two levels of an agent: the planner on its own thread and the tracker
// on the caller's (control) thread, exchanging the latest plan through a
// mailbox. The planner never blocks control: the tracker reads whatever plan
// is in force.
//
// Lockstep (deterministic): with planner period P ticks, the planner starts
// from the state of every tick T = 0, P, 2P, ... and that plan is in force
// from tick T + P to T + 2P. At tick T + P the control thread waits for it
// (the server waits for the control anyway), so what the tracker sees does
// not depend on thread timing.
// Real time: the planner replans from the newest state at its rate on the
// wall clock, and the tracker uses the newest plan as soon as it exists.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>

#include "agents/controller.h"
#include "agents/mailbox.h"

namespace pitwall {

// Which ticks plan and which plan is in force, in lockstep.
struct PlanSchedule {
  uint64_t period = 100;  // physics ticks between plans (a multiple of the state period)
  bool is_request(uint64_t tick) const { return tick % period == 0; }
  // Source tick of the plan in force at `tick`, or -1 before the first one.
  int64_t source_in_force(uint64_t tick) const {
    const int64_t last = static_cast<int64_t>(tick / period * period);
    return last - static_cast<int64_t>(period);
  }
  static PlanSchedule from_config(const proto::RaceConfig& config);
};

class ControlLoop {
 public:
  using PlanSink = std::function<void(const proto::Plan&)>;
  ControlLoop(Controller controller, const proto::RaceConfig& config, int kart_index, PlanSink on_plan);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // Called for every state message of the race, in tick order.
  Controls on_state(const proto::WorldState& state);
  bool hierarchical() const { return static_cast<bool>(controller_.planner); }
  uint64_t plans_made() const { return plans_made_.load(); }
  const proto::Plan* plan_in_force() const { return in_force_.get(); }

 private:
  void planner_main();

  Controller controller_;
  bool lockstep_;
  uint32_t kart_id_;
  PlanSchedule schedule_;
  double planner_period_s_;
  PlanSink on_plan_;
  Mailbox<proto::WorldState> requests_;
  Mailbox<proto::Plan> plans_;
  std::shared_ptr<const proto::Plan> in_force_;
  std::atomic<uint64_t> plans_made_{0};
  std::thread planner_thread_;
};

}  // namespace pitwall
