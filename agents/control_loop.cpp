#include "agents/control_loop.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "common/config.h"
#include "common/scheduling.h"

namespace pitwall {

PlanSchedule PlanSchedule::from_config(const proto::RaceConfig& config) {
  const uint64_t per_state = static_cast<uint64_t>(ticks_per_state(config));
  const double ticks = config.timing().physics_hz() / config.timing().planner_hz();
  const uint64_t states =
      std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(ticks / static_cast<double>(per_state))));
  return PlanSchedule{states * per_state};
}

ControlLoop::ControlLoop(Controller controller, const proto::RaceConfig& config, int kart_index, PlanSink on_plan)
    : controller_(std::move(controller)),
      lockstep_(config.mode() == proto::MODE_LOCKSTEP),
      kart_id_(config.karts(kart_index).id()),
      schedule_(PlanSchedule::from_config(config)),
      planner_period_s_(1.0 / config.timing().planner_hz()),
      on_plan_(std::move(on_plan)) {
  if (controller_.planner) planner_thread_ = std::thread([this] { planner_main(); });
}

ControlLoop::~ControlLoop() {
  requests_.close();
  plans_.close();
  if (planner_thread_.joinable()) planner_thread_.join();
}

void ControlLoop::planner_main() {
  sched::leave_realtime();  // the control path keeps the core; the search takes what is left
  uint64_t seen = 0;
  auto next = std::chrono::steady_clock::now();
  while (!requests_.closed()) {
    auto state = requests_.wait_newer(seen, std::chrono::milliseconds(100), &seen);
    if (!state) continue;
    proto::Plan plan;
    try {
      plan = controller_.planner->plan(*state);
    } catch (const std::exception& e) {
      spdlog::error("planner failed at tick {}: {}", state->tick(), e.what());
      plan.Clear();
    }
    plan.set_kart(kart_id_);
    plan.set_tick(state->tick());
    plan.set_effective_tick(lockstep_ ? state->tick() + schedule_.period : state->tick());
    // Publish before the mailbox releases the control thread: in lockstep the
    // plan then leaves before the control of the tick it comes into force,
    // so the server records it at the same point in every run.
    if (on_plan_) on_plan_(plan);
    ++plans_made_;
    plans_.post(plan);
    if (!lockstep_) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(planner_period_s_));
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;
      std::this_thread::sleep_until(next);
    }
  }
}

Controls ControlLoop::on_state(const proto::WorldState& state) {
  if (controller_.planner) {
    const uint64_t tick = state.tick();
    if (lockstep_) {
      if (schedule_.is_request(tick)) {
        const int64_t source = schedule_.source_in_force(tick);
        if (source >= 0) {
          // The plan made from `source` comes into force now: wait for it.
          auto plan = plans_.wait_for([&](const proto::Plan& p) { return static_cast<int64_t>(p.tick()) >= source; },
                                      std::chrono::seconds(60));
          if (!plan)
            spdlog::error("plan from tick {} not ready at tick {}; keeping the previous plan", source, tick);
          else
            in_force_ = plan;
        }
        requests_.post(state);
      }
    } else {
      requests_.post(state);
      if (auto p = plans_.latest()) in_force_ = std::move(p);
    }
  }
  Controls cmd = controller_.tracker->control(state, in_force_.get());
  if (!std::isfinite(cmd.throttle) || !std::isfinite(cmd.steer)) {
    spdlog::error("tracker produced a non-finite command at tick {}; braking", state.tick());
    cmd = Controls{-1.0, 0.0};
  }
  cmd.throttle = std::clamp(cmd.throttle, -1.0, 1.0);
  cmd.steer = std::clamp(cmd.steer, -1.0, 1.0);
  return cmd;
}

}  // namespace pitwall
