#include "agents/controllers/follow_guard.h"

#include <algorithm>

#include "agents/parts/follow_guard.h"

namespace pitwall {
namespace {

class FollowGuarded : public Tracker {
 public:
  FollowGuarded(ControllerContext& ctx, std::unique_ptr<Tracker> inner)
      : index_(ctx.kart_index), guard_(ctx.track, ctx.config, ctx.params), inner_(std::move(inner)) {}

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    Controls c = inner_->control(state, plan);
    const auto& me = state.karts(index_);
    if (me.finished() || me.dnf()) return c;
    if (const auto cap = guard_.throttle_cap(state, index_)) c.throttle = std::min(c.throttle, *cap);
    return c;
  }

  void interrupted() override { inner_->interrupted(); }

 private:
  int index_;
  FollowGuard guard_;
  std::unique_ptr<Tracker> inner_;
};

}  // namespace

std::unique_ptr<Tracker> wear_follow_guard(ControllerContext& ctx, std::unique_ptr<Tracker> inner) {
  if (!(ctx.params.number("follow_guard_time") > 0.0)) return inner;
  return std::make_unique<FollowGuarded>(ctx, std::move(inner));
}

}  // namespace pitwall
