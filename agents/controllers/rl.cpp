// mcts-rl, fixed-rl and e2e: the paper's MARL low-level controllers. The
// actor trained by pitwall-train (tools/train/) runs here with Eigen
// (agents/policy/mlp.h), on the observation it was trained on
// (agents/policy/driver.h), every `decision_ticks` physics ticks; the
// command is held in between. Parts:
//
//   mcts-rl   the MCTS planner (mcts_planner.h), the policy tracker on plan
//             targets (agents/parts/targets.h: before the first plan the
//             kart's lane at the racing line's speed; made drivable at
//             min_lane_radius 12 m: no lane tighter than that in a corner,
//             speed within its grip; chosen by solo trials on the complex
//             track, docs/training.md), the lane guard (lane_guard.h),
//             the recovery reflex (recovery.h)
//   fixed-rl  the policy tracker on racing-line targets (min_lane_radius
//             default 0: off), the lane guard, the recovery reflex
//   e2e       the policy tracker on checkpoint targets (the policy sees only
//             the track ahead), the lane guard (at a count of L only), the
//             recovery reflex
//
// The reflex is beside the policy, not part of it: the agent logs each
// recovery, and the committed evaluations are given with and without it.
//
// Param `policy`: the policy file (default: $PITWALL_POLICY_DIR/<controller>.policy,
// else policies/<controller>.policy in the source tree). The kind of targets,
// their count, the kart slots, frames, decision ticks, ray range and kart
// sensing range come from the driver spec the policy carries
// (proto/policy.proto DriverSpec); a policy trained for other targets is refused.
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>
#include <optional>

#include "agents/controller.h"
#include "agents/controllers/follow_guard.h"
#include "agents/controllers/lane_guard.h"
#include "agents/controllers/mcts_planner.h"
#include "agents/controllers/recovery.h"
#include "agents/controllers/sources.h"
#include "agents/parts/follow_guard.h"
#include "agents/parts/lane_guard.h"
#include "agents/parts/targets.h"
#include "agents/policy/driver.h"
#include "agents/policy/mlp.h"
#include "common/textproto.h"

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

const PartSpec kPolicyPart{
    "tracker",
    "policy",
    "a trained actor on its observation, deciding every decision_ticks (the policy's spec)",
    {{"policy", "<controller>.policy", "the policy file (in $PITWALL_POLICY_DIR or policies/)"}}};

proto::Policy load_policy_proto(const std::string& path) {
  proto::Policy p;
  const std::string bytes = read_file(path);
  if (!p.ParseFromString(bytes)) throw std::runtime_error("not a policy file");
  return p;
}

class PolicyTracker : public Tracker {
 public:
  // `line`: the controller's racing line (empty for checkpoint targets), read
  // once and shared with its lane guard.
  PolicyTracker(ControllerContext& ctx, const std::string& name, TargetKind kind, RacingLine line)
      : track_(ctx.track), config_(ctx.config), index_(ctx.kart_index), line_(std::move(line)) {
    const std::string path = ctx.params.text("policy", default_policy_path(name));
    load(path, name, kind);
    if (ctx.config.karts_size() > spec_.observation.karts)
      throw ConfigError(name + ": the policy observes at most " + std::to_string(spec_.observation.karts) +
                        " karts, the race has " + std::to_string(ctx.config.karts_size()));
    if (mlp_->inputs() != spec_.inputs() || mlp_->outputs() != policy::kOutputs)
      throw ConfigError(name + ": policy " + path + " has " + std::to_string(mlp_->inputs()) + " inputs and " +
                        std::to_string(mlp_->outputs()) + " outputs, the observation needs " +
                        std::to_string(spec_.inputs()) + " and " + std::to_string(policy::kOutputs));
    source_.emplace(make_targets(ctx, kind, line_));
    observer_.emplace(spec_);
  }

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    if (next_decision_ && state.tick() < *next_decision_) return held_;
    next_decision_ = state.tick() + static_cast<uint64_t>(spec_.decision_ticks);
    const std::vector<Target> targets = source_->ahead(state.karts(index_), plan, spec_.observation.targets);
    const auto& x = observer_->push(track_, config_, state, index_, targets);
    held_ = policy::to_controls(policy::greedy_action(mlp_->forward(x).data()));
    return held_;
  }

  // After a reflex drove, decide afresh at the next call.
  void interrupted() override { next_decision_.reset(); }

 private:
  void load(const std::string& path, const std::string& name, TargetKind kind) {
    proto::Policy policy;
    try {
      policy = load_policy_proto(path);
      mlp_.emplace(Mlp::from_proto(policy));
    } catch (const std::exception& e) {
      throw ConfigError(name + ": policy " + path + ": " + e.what());
    }
    try {
      spec_ = policy::driver_spec(policy);
    } catch (const std::exception& e) {
      throw ConfigError(name + ": policy " + path + ": " + e.what());
    }
    if (spec_.targets != kind)
      throw ConfigError(name + ": policy " + path + " was trained with " + target_kind_name(spec_.targets) +
                        " targets, this controller gives " + target_kind_name(kind) + " targets");
    spdlog::info("{}: policy {} ({} steps, git {})", name, path, policy.provenance().steps(),
                 policy.provenance().git_revision());
  }

  const Track& track_;
  const proto::RaceConfig& config_;
  int index_;
  policy::DriverSpec spec_;
  std::optional<Mlp> mlp_;
  std::optional<policy::Observer> observer_;
  RacingLine line_;
  std::optional<TargetSource> source_;
  std::optional<uint64_t> next_decision_;
  Controls held_;
};

// A policy controller: the policy tracker on `kind` targets wearing the lane
// guard under the recovery reflex, under the MCTS planner for plan targets.
// The guard reads the kart's intended lane from the plan (plan targets) or
// the racing line (racing-line targets); e2e has neither, so it is guarded
// where the referee's count is at L, and at L - 1 once out of its lane
// (lane_guard_commit). Every policy tracker also wears the follow guard
// (follow_guard.h): the policies close up to the kart ahead.
Controller make_rl(ControllerContext& ctx, const std::string& name, TargetKind kind) {
  Controller c;
  if (kind == TargetKind::Plan) c.planner = std::make_unique<MctsPlanner>(ctx, name);
  RacingLine line;  // checkpoint targets need none
  if (kind != TargetKind::Checkpoints) line = racing_line_for(ctx, name);
  std::unique_ptr<Tracker> policy = std::make_unique<PolicyTracker>(ctx, name, kind, line);
  policy = wear_lane_guard(ctx, std::move(policy),
                           kind == TargetKind::RacingLine ? std::optional<RacingLine>(line) : std::nullopt);
  policy = wear_follow_guard(ctx, std::move(policy));
  c.tracker = wear_recovery(ctx, std::move(policy));
  return c;
}

const RegisterController reg_mcts_rl({"mcts-rl",
                                      "MCTS tactical planner + MARL (MA-POCA) policy tracking its waypoints",
                                      {&kMctsPlannerPart, &kPolicyPart, &kTargetsPart, &kRacingLinePart, &kRecoveryPart,
                                       &kLaneGuardPart, &kFollowGuardPart}},
                                     [](ControllerContext& ctx) { return make_rl(ctx, "mcts-rl", TargetKind::Plan); });

const RegisterController reg_fixed_rl(
    {"fixed-rl",
     "MARL (MA-POCA) policy tracking the precomputed racing line",
     {&kPolicyPart, &kTargetsPart, &kRacingLinePart, &kRecoveryPart, &kLaneGuardPart, &kFollowGuardPart}},
    [](ControllerContext& ctx) { return make_rl(ctx, "fixed-rl", TargetKind::RacingLine); });

const RegisterController reg_e2e({"e2e",
                                  "MARL (MA-POCA) policy end to end: sees only the checkpoints ahead",
                                  {&kPolicyPart, &kRecoveryPart, &kLaneGuardPart, &kFollowGuardPart}},
                                 [](ControllerContext& ctx) { return make_rl(ctx, "e2e", TargetKind::Checkpoints); });

}  // namespace
}  // namespace pitwall
