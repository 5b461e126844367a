// mcts-rl, fixed-rl and e2e: the paper's MARL low-level controllers. The
// actor trained by pitwall-train (tools/train/) runs here with Eigen
// (agents/policy/mlp.h), on the observation it was trained on
// (agents/policy/driver.h), every `decision_ticks` physics ticks; the
// command is held in between.
//
//   mcts-rl   targets = the MCTS plan in force (agents/controllers/mcts_planner.h);
//             before the first plan: the kart's lane at the racing line's speed;
//             made drivable (policy::make_drivable, param min_lane_radius, 12 m:
//             no lane tighter than that in a corner, speed within its grip;
//             chosen by solo trials on the complex track, docs/training.md)
//   fixed-rl  targets = the racing line (param `raceline`, default beside the track);
//             param min_lane_radius (default 0: off) makes them drivable as mcts-rl's
//   e2e       targets = checkpoint centres: the policy sees only the track ahead
//
// Recovery (params stuck_s 1.0, recover_s 1.0, rejoin_s 2.0, rejoin_speed
// 6.0; stuck_s 0 turns it off): a kart slower than 0.5 m/s for stuck_s of
// race time - wedged against a wall or a kart, which the ovals rarely taught -
//   1. backs out: reverses for recover_s (at most 3 m/s) with the steer that
//      turns its nose back towards the track's direction; with step 2 on, a
//      kart facing backwards (more than 90 degrees off) skips this: the way
//      out is ahead;
//   2. rejoins for rejoin_s (0: skip): turns round at full lock at 3 m/s while
//      it faces backwards, then the lane follower (lane_follower.h) on the
//      lane nearest the centre line, capped at rejoin_speed, drives -
//      the policy otherwise drove straight back into the wall it had backed
//      away from (docs/training.md);
// then hands back to the policy. A reflex beside the policy, not part of it:
// the agent logs each recovery, and the committed evaluations are given with
// and without it.
//
// Param `policy`: the policy file (default: $PITWALL_POLICY_DIR/<controller>.policy,
// else policies/<controller>.policy in the source tree). Frames, decision
// ticks, the kart sensing range and the kind of targets come from the training config stored in the
// policy's provenance; a policy trained for other targets is refused.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <optional>

#include "agents/controller.h"
#include "agents/controllers/lane_follower.h"
#include "agents/controllers/mcts_planner.h"
#include "agents/controllers/racing_line_param.h"
#include "agents/policy/driver.h"
#include "agents/policy/mlp.h"
#include "common/textproto.h"
#include "proto/train.pb.h"

#ifndef PITWALL_POLICY_DIR
#define PITWALL_POLICY_DIR "policies"
#endif

namespace pitwall {
namespace {

std::string default_policy_path(const std::string& controller) {
  const char* dir = std::getenv("PITWALL_POLICY_DIR");
  return (std::filesystem::path(dir != nullptr && *dir != '\0' ? dir : PITWALL_POLICY_DIR) / (controller + ".policy"))
      .string();
}

class RlTracker : public Tracker {
 public:
  RlTracker(ControllerContext& ctx, const std::string& name, proto::TrainConfig::Targets targets)
      : track_(ctx.track), config_(ctx.config), index_(ctx.kart_index), targets_(targets) {
    const std::string path = ctx.params.text("policy", default_policy_path(name));
    proto::Policy policy;
    try {
      policy = load_policy_proto(path);
      mlp_.emplace(Mlp::from_proto(policy));
    } catch (const std::exception& e) {
      throw ConfigError(name + ": policy " + path + ": " + e.what());
    }
    proto::TrainConfig train;
    try {
      parse_text(policy.provenance().config_text(), path + " (provenance)", train, false);
    } catch (const std::exception& e) {
      throw ConfigError(name + ": policy " + path + " has no readable training config: " + e.what());
    }
    if (train.targets() != targets)
      throw ConfigError(name + ": policy " + path + " was trained with " +
                        proto::TrainConfig::Targets_Name(train.targets()) + ", this controller gives " +
                        proto::TrainConfig::Targets_Name(targets));
    spec_.frames = static_cast<int>(train.frames());
    spec_.decision_ticks = static_cast<int>(train.decision_ticks());
    spec_.observation.kart_range = train.kart_range();
    if (ctx.config.karts_size() > spec_.observation.karts)
      throw ConfigError(name + ": the policy observes at most " + std::to_string(spec_.observation.karts) +
                        " karts, the race has " + std::to_string(ctx.config.karts_size()));
    if (mlp_->inputs() != spec_.inputs() || mlp_->outputs() != policy::kOutputs)
      throw ConfigError(name + ": policy " + path + " has " + std::to_string(mlp_->inputs()) + " inputs and " +
                        std::to_string(mlp_->outputs()) + " outputs, the observation needs " +
                        std::to_string(spec_.inputs()) + " and " + std::to_string(policy::kOutputs));
    if (targets != proto::TrainConfig::TARGETS_CENTRES) line_ = racing_line_for(ctx, name);
    if (targets != proto::TrainConfig::TARGETS_CENTRES)
      min_lane_radius_ = ctx.params.number("min_lane_radius", targets == proto::TrainConfig::TARGETS_PLAN ? 12.0 : 0.0);
    observer_.emplace(spec_);
    stuck_s_ = ctx.params.number("stuck_s", 1.0);
    recover_s_ = ctx.params.number("recover_s", 1.0);
    rejoin_s_ = ctx.params.number("rejoin_s", 2.0);
    const double rejoin_speed = ctx.params.number("rejoin_speed", 6.0);
    if (stuck_s_ > 0.0 && rejoin_s_ > 0.0) {
      google::protobuf::Map<std::string, std::string> lf;
      lf["lane"] = std::to_string(track_.lane_at(0.0));
      lf["max_speed"] = std::to_string(rejoin_speed);
      Params params(lf, name + " rejoin");
      ControllerContext rejoin_ctx{ctx.track, ctx.config, ctx.kart, ctx.kart_index, params};
      rejoin_ = make_lane_follower(rejoin_ctx);
    }
    spdlog::info("{}: policy {} ({} steps, git {})", name, path, policy.provenance().steps(),
                 policy.provenance().git_revision());
  }

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    const auto& ego = state.karts(index_);
    if (stuck_s_ > 0.0 && !ego.finished()) {
      // The stuck clock runs only outside a recovery (rejoin_until_ >= recover_until_).
      if (state.time() >= rejoin_until_) {
        if (std::abs(ego.speed()) >= 0.5) slow_since_ = state.time();
        if (state.time() - slow_since_ >= stuck_s_) start_recovery(ego, state.time());
      }
      if (state.time() < recover_until_) return recovering(ego);
      if (state.time() < rejoin_until_) return rejoining(state, plan);
    }
    if (next_decision_ && state.tick() < *next_decision_) return held_;
    next_decision_ = state.tick() + static_cast<uint64_t>(spec_.decision_ticks);
    const int k = spec_.observation.targets;
    std::vector<Target> targets;
    switch (targets_) {
      case proto::TrainConfig::TARGETS_PLAN:
        targets = policy::plan_targets(track_, plan, ego, k, line_.speed_at(ego.s()));
        break;
      case proto::TrainConfig::TARGETS_RACING_LINE:
        targets = policy::raceline_targets(track_, line_, ego, k);
        break;
      case proto::TrainConfig::TARGETS_CENTRES:
        targets = policy::centre_targets(k, config_.physics().top_speed());
        break;
    }
    // mcts-rl by default, fixed-rl when asked (e2e never: min_lane_radius_ stays 0).
    if (min_lane_radius_ > 0.0) policy::make_drivable(track_, ego, ego.lateral_limit(), min_lane_radius_, targets);
    const auto& x = observer_->push(track_, config_, state, index_, targets);
    const auto& y = mlp_->forward(x);
    const policy::Action a = policy::greedy_action(y.data());
    policy::to_controls(a, held_.throttle, held_.steer);
    return held_;
  }

 private:
  void start_recovery(const proto::KartState& ego, double now) {
    // Facing backwards, the way out is ahead (with no rejoin step, back out anyway).
    const bool backwards = rejoin_ && std::abs(heading_error(ego)) > std::numbers::pi / 2;
    recover_until_ = now + (backwards ? 0.0 : recover_s_);
    rejoin_until_ = recover_until_ + (rejoin_ ? rejoin_s_ : 0.0);
    slow_since_ = rejoin_until_;
    ++recoveries_;
    spdlog::warn(
        "kart {}: stuck at {:.1f} s (checkpoint {}{}): reversing for {:.1f} s, rejoining for {:.1f} s (recovery {})",
        ego.kart(), now, ego.checkpoint(), backwards ? ", facing backwards" : "", recover_until_ - now,
        rejoin_until_ - recover_until_, recoveries_);
    next_decision_.reset();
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

  static proto::Policy load_policy_proto(const std::string& path) {
    proto::Policy p;
    const std::string bytes = read_file(path);
    if (!p.ParseFromString(bytes)) throw std::runtime_error("not a policy file");
    return p;
  }

  const Track& track_;
  const proto::RaceConfig& config_;
  int index_;
  proto::TrainConfig::Targets targets_;
  policy::DriverSpec spec_;
  std::optional<Mlp> mlp_;
  std::optional<policy::Observer> observer_;
  RacingLine line_;
  double min_lane_radius_ = 0.0;
  double stuck_s_ = 1.0, recover_s_ = 1.0, rejoin_s_ = 2.0, slow_since_ = 0.0, recover_until_ = -1.0,
         rejoin_until_ = -1.0;
  std::unique_ptr<Tracker> rejoin_;  // the lane follower of step 2, when rejoin_s > 0
  int recoveries_ = 0;
  std::optional<uint64_t> next_decision_;
  Controls held_;
};

const RegisterController reg_mcts_rl("mcts-rl", "MCTS tactical planner + MARL (MA-POCA) policy tracking its waypoints",
                                     [](ControllerContext& ctx) {
                                       Controller c;
                                       c.planner = std::make_unique<MctsPlanner>(ctx, "mcts-rl");
                                       c.tracker = std::make_unique<RlTracker>(ctx, "mcts-rl",
                                                                               proto::TrainConfig::TARGETS_PLAN);
                                       return c;
                                     });

const RegisterController reg_fixed_rl("fixed-rl", "MARL (MA-POCA) policy tracking the precomputed racing line",
                                      [](ControllerContext& ctx) {
                                        Controller c;
                                        c.tracker = std::make_unique<RlTracker>(
                                            ctx, "fixed-rl", proto::TrainConfig::TARGETS_RACING_LINE);
                                        return c;
                                      });

const RegisterController reg_e2e("e2e", "MARL (MA-POCA) policy end to end: sees only the checkpoints ahead",
                                 [](ControllerContext& ctx) {
                                   Controller c;
                                   c.tracker =
                                       std::make_unique<RlTracker>(ctx, "e2e", proto::TrainConfig::TARGETS_CENTRES);
                                   return c;
                                 });

}  // namespace
}  // namespace pitwall
