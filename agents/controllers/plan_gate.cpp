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
        in_curves_(ctx.params.number("plan_curves") != 0.0),
        inner_(std::move(inner)) {}

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    const bool pass = rival_ahead(track_, state, index_, min_gap_, max_gap_) &&
                      (in_curves_ || on_straights(track_, state.karts(index_).s()));
    return inner_->control(state, pass ? plan : nullptr);
  }

  void interrupted() override { inner_->interrupted(); }

 private:
  const Track& track_;
  int index_;
  double min_gap_, max_gap_;
  bool in_curves_;
  std::unique_ptr<Tracker> inner_;
};

}  // namespace

const PartSpec kPlanGatePart{
    "reflex",
    "plan-gate",
    "the plan only for a pass: a rival ahead within plan_gap, on straights; else the racing line",
    {{"plan_gap", "15", "follow the plan while a rival is ahead by a kart length to this, m (0: always)"},
     {"plan_curves", "0", "0: the pass on straights only (this section and the next); 1: through curves too"}}};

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

bool on_straights(const Track& track, double s) {
  const int c = track.checkpoint_at(s);
  return track.is_straight(c) && track.is_straight(c + 1);
}

std::unique_ptr<Tracker> wear_plan_gate(ControllerContext& ctx, std::unique_ptr<Tracker> inner) {
  if (!(ctx.params.number("plan_gap") > 0.0)) return inner;
  return std::make_unique<PlanGated>(ctx, std::move(inner));
}

}  // namespace pitwall
