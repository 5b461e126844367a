#include "tools/tournament/shadow.h"

#include <memory>

#include "agents/control_loop.h"
#include "agents/controllers/mcts_planner.h"
#include "common/config.h"

namespace pitwall::tournament {

void CheckpointTimes::restore(proto::WorldState& state) {
  for (const auto& k : state.karts())
    if (!times_.count(k.kart())) {
      auto& t = times_[k.kart()];
      t.assign(static_cast<size_t>(checkpoints_), -1.0);
      if (checkpoints_ > 0 && k.checkpoint() < t.size() && k.passed() == 0) t[k.checkpoint()] = 0.0;
    }
  for (const auto& e : state.events())
    if (e.kind() == proto::Event::CHECKPOINT)
      if (auto it = times_.find(e.kart()); it != times_.end() && e.checkpoint() < it->second.size())
        it->second[e.checkpoint()] = e.time();
  for (auto& k : *state.mutable_karts()) {
    const auto& t = times_.at(k.kart());
    k.mutable_checkpoint_times()->Assign(t.begin(), t.end());
  }
}

bool shadow_request(const proto::RaceConfig& config, uint64_t tick) {
  return PlanSchedule::from_config(config).is_request(tick);
}

namespace {

// One kart's planner: the hierarchical teams' MctsPlanner with its defaults
// but the budget, in lockstep (iterations only) whatever the race's mode.
class KartShadow {
 public:
  KartShadow(const proto::RaceConfig& race, const Track& track, int index, int64_t iterations)
      : config_(lockstep_copy(race)),
        kart_(shadow_kart(config_.karts(index), iterations)),
        params_(kart_.params(), "shadow planner", {&kMctsPlannerPart}),
        ctx_{track, config_, kart_, index, params_},
        planner_(std::make_unique<MctsPlanner>(ctx_, "shadow")) {}
  KartShadow(const KartShadow&) = delete;
  KartShadow& operator=(const KartShadow&) = delete;
  proto::Plan plan(const proto::WorldState& state) { return planner_->plan(state); }

 private:
  static proto::RaceConfig lockstep_copy(proto::RaceConfig c) {
    c.set_mode(proto::MODE_LOCKSTEP);
    return c;
  }
  static proto::KartConfig shadow_kart(proto::KartConfig k, int64_t iterations) {
    k.set_controller("shadow");
    k.clear_params();
    (*k.mutable_params())["iterations"] = std::to_string(iterations);
    return k;
  }
  proto::RaceConfig config_;
  proto::KartConfig kart_;
  Params params_;
  ControllerContext ctx_;
  std::unique_ptr<MctsPlanner> planner_;
};

}  // namespace

std::vector<proto::Plan> shadow_plans(const proto::RaceConfig& config, const Track& track,
                                      const std::vector<proto::WorldState>& states, const std::set<uint32_t>& karts,
                                      int64_t iterations) {
  const uint64_t period = PlanSchedule::from_config(config).period;
  std::vector<proto::Plan> out;
  for (const uint32_t id : karts) {
    const int index = kart_index(config, id);
    if (index < 0) continue;
    KartShadow shadow(config, track, index, iterations);
    for (const auto& st : states) {
      if (index >= st.karts_size()) continue;
      proto::Plan p = shadow.plan(st);
      p.set_kart(id);
      p.set_tick(st.tick());
      p.set_effective_tick(st.tick() + period);
      p.set_planner("shadow");
      out.push_back(std::move(p));
    }
  }
  return out;
}

}  // namespace pitwall::tournament
