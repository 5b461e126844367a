#include "agents/controllers/recovery.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "agents/controllers/lane_follower.h"

namespace pitwall {
namespace {

class Recovery : public Tracker {
 public:
  Recovery(ControllerContext& ctx, std::unique_ptr<Tracker> inner)
      : track_(ctx.track), index_(ctx.kart_index), inner_(std::move(inner)) {
    const Params& p = ctx.params;
    stuck_s_ = p.number("stuck_s");
    recover_s_ = p.number("recover_s");
    rejoin_s_ = p.number("rejoin_s");
    if (rejoin_s_ > 0.0) {
      google::protobuf::Map<std::string, std::string> lf;
      lf["lane"] = std::to_string(track_.lane_at(0.0));
      lf["max_speed"] = std::to_string(p.number("rejoin_speed"));
      rejoin_ = make_lane_follower(ctx.track, ctx.config, ctx.kart_index, lf, p.owner() + " rejoin");
    }
  }

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    const auto& ego = state.karts(index_);
    if (!ego.finished()) {
      // The stuck clock runs only outside a recovery (rejoin_until_ >= recover_until_).
      if (state.time() >= rejoin_until_) {
        if (std::abs(ego.speed()) >= 0.5) slow_since_ = state.time();
        if (state.time() - slow_since_ >= stuck_s_) start_recovery(ego, state.time());
      }
      if (state.time() < recover_until_) return recovering(ego);
      if (state.time() < rejoin_until_) return rejoining(state, plan);
    }
    return inner_->control(state, plan);
  }

  void interrupted() override { inner_->interrupted(); }

 private:
  void start_recovery(const proto::KartState& ego, double now) {
    // Facing backwards, the way out is ahead (with no rejoin step, back out
    // anyway) - unless the last recovery turned round from here and got
    // nowhere: the nose is at a wall.
    const bool backwards = rejoin_ && std::abs(heading_error(ego)) > std::numbers::pi / 2;
    const bool blocked = backwards && turned_round_ && std::hypot(ego.x() - turn_x_, ego.y() - turn_y_) < kNoProgress;
    turned_round_ = backwards && !blocked;
    turn_x_ = ego.x();
    turn_y_ = ego.y();
    recover_until_ = now + (turned_round_ ? 0.0 : recover_s_);
    rejoin_until_ = recover_until_ + (rejoin_ ? rejoin_s_ : 0.0);
    slow_since_ = rejoin_until_;
    ++recoveries_;
    spdlog::warn(
        "kart {}: stuck at {:.1f} s (checkpoint {}{}): reversing for {:.1f} s, rejoining for {:.1f} s (recovery {})",
        ego.kart(), now, ego.checkpoint(),
        blocked ? ", facing backwards, the last turn-round got nowhere" : (backwards ? ", facing backwards" : ""),
        recover_until_ - now, rejoin_until_ - recover_until_, recoveries_);
    inner_->interrupted();
  }
  // Reverse, steering so that the nose turns towards the track's direction
  // (in reverse a left steer turns the nose right).
  Controls recovering(const proto::KartState& ego) const {
    return Controls{ego.speed() > -kMaxReverse ? -1.0 : 0.0, heading_error(ego) > 0.0 ? -1.0 : 1.0};
  }
  // Facing more than 90 degrees off the track's direction: turn round at full
  // lock, forward, at a walking pace (pure pursuit steers weakly with the
  // target behind); then the lane follower.
  Controls rejoining(const proto::WorldState& state, const proto::Plan* plan) {
    const auto& ego = state.karts(index_);
    const double err = heading_error(ego);
    if (std::abs(err) > std::numbers::pi / 2)
      return Controls{std::clamp(0.6 * (kTurnRound - ego.speed()), -1.0, 1.0), err > 0.0 ? 1.0 : -1.0};
    return rejoin_->control(state, plan);
  }
  // The track's direction minus the kart's heading, in (-pi, pi].
  double heading_error(const proto::KartState& ego) const {
    return std::remainder(track_.heading(ego.s()) - ego.heading(), 2.0 * std::numbers::pi);
  }
  static constexpr double kMaxReverse = 3.0;  // m/s: backing out, not racing backwards
  static constexpr double kTurnRound = 3.0;   // m/s
  static constexpr double kNoProgress = 1.0;  // m: a turn-round that moved less got nowhere

  const Track& track_;
  int index_;
  std::unique_ptr<Tracker> inner_;
  std::unique_ptr<Tracker> rejoin_;  // the lane follower of step 2, when rejoin_s > 0
  double stuck_s_ = 1.0, recover_s_ = 1.0, rejoin_s_ = 2.0, slow_since_ = 0.0, recover_until_ = -1.0,
         rejoin_until_ = -1.0;
  bool turned_round_ = false;  // the last recovery turned round, from (turn_x_, turn_y_)
  double turn_x_ = 0.0, turn_y_ = 0.0;
  int recoveries_ = 0;
};

}  // namespace

const PartSpec kRecoveryPart{"reflex",
                             "recovery",
                             "stuck (< 0.5 m/s): back out, rejoin on the lane follower, hand back",
                             {{"stuck_s", "1", "slow this long counts as stuck, s (0: reflex off)"},
                              {"recover_s", "1", "reverse this long, s"},
                              {"rejoin_s", "2", "then the lane follower this long, s (0: skip)"},
                              {"rejoin_speed", "6", "the lane follower's speed cap, m/s"}}};

std::unique_ptr<Tracker> wear_recovery(ControllerContext& ctx, std::unique_ptr<Tracker> inner) {
  if (!(ctx.params.number("stuck_s") > 0.0)) return inner;
  return std::make_unique<Recovery>(ctx, std::move(inner));
}

}  // namespace pitwall
