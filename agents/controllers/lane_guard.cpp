#include "agents/controllers/lane_guard.h"

#include <algorithm>

#include "agents/controllers/pursuit.h"
#include "agents/parts/lane_guard.h"

namespace pitwall {
namespace {

class LaneGuarded : public Tracker {
 public:
  LaneGuarded(ControllerContext& ctx, std::unique_ptr<Tracker> inner, std::optional<RacingLine> line)
      : track_(ctx.track),
        min_turn_radius_(ctx.config.physics().min_turn_radius()),
        index_(ctx.kart_index),
        guard_(ctx.track, ctx.config, ctx.params),
        line_(std::move(line)),
        inner_(std::move(inner)) {}

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    Controls c = inner_->control(state, plan);
    const auto& me = state.karts(index_);
    if (me.finished() || me.dnf()) return c;
    const LaneGuard::Hold hold = guard_.hold(me, guard_.intended_lane(me, plan, line_ ? &*line_ : nullptr));
    if (hold.side == 0) return c;
    const double centre = track_.lane_offset(hold.lane);
    const double back = pursuit::steer_to(me, track_.point(me.s() + guard_.lookahead(), centre), min_turn_radius_);
    c.steer = hold.side > 0 ? std::min(c.steer, back) : std::max(c.steer, back);
    return c;
  }

  void interrupted() override { inner_->interrupted(); }

 private:
  const Track& track_;
  double min_turn_radius_;
  int index_;
  LaneGuard guard_;
  std::optional<RacingLine> line_;
  std::unique_ptr<Tracker> inner_;
};

}  // namespace

std::unique_ptr<Tracker> wear_lane_guard(ControllerContext& ctx, std::unique_ptr<Tracker> inner,
                                         std::optional<RacingLine> line) {
  if (!(ctx.params.number("lane_guard") > 0.0)) return inner;
  return std::make_unique<LaneGuarded>(ctx, std::move(inner), std::move(line));
}

}  // namespace pitwall
