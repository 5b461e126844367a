#include "agents/controllers/plan_gate.h"

namespace pitwall {
namespace {

class PlanGated : public Tracker {
 public:
  PlanGated(ControllerContext& ctx, std::unique_ptr<Tracker> inner)
      : track_(ctx.track),
        index_(ctx.kart_index),
        min_gap_(ctx.config.physics().length()),
        max_gap_(ctx.params.number("plan_gap")),
        inner_(std::move(inner)) {}

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    return inner_->control(state, rival_ahead(track_, state, index_, min_gap_, max_gap_) ? plan : nullptr);
  }

  void interrupted() override { inner_->interrupted(); }

 private:
  const Track& track_;
  int index_;
  double min_gap_, max_gap_;
  std::unique_ptr<Tracker> inner_;
};

}  // namespace

const PartSpec kPlanGatePart{
    "reflex",
    "plan-gate",
    "the plan only for a pass: a rival ahead within plan_gap; else the racing line",
    {{"plan_gap", "15", "follow the plan while a rival is ahead by a kart length to this, m (0: always)"}}};

bool rival_ahead(const Track& track, const proto::WorldState& state, int index, double min_gap, double max_gap) {
  const auto& me = state.karts(index);
  for (int j = 0; j < state.karts_size(); ++j) {
    const auto& other = state.karts(j);
    if (j == index || other.team() == me.team() || other.finished() || other.dnf()) continue;
    const double ahead = track.forward_distance(me.s(), other.s());
    if (ahead > min_gap && ahead <= max_gap) return true;
  }
  return false;
}

std::unique_ptr<Tracker> wear_plan_gate(ControllerContext& ctx, std::unique_ptr<Tracker> inner) {
  if (!(ctx.params.number("plan_gap") > 0.0)) return inner;
  return std::make_unique<PlanGated>(ctx, std::move(inner));
}

}  // namespace pitwall
