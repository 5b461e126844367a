// mcts-stanley: the MCTS tactical planner with a Stanley-style tracker,
// wearing the recovery reflex. Written as the example of a new controller
// built in one file from parts already on the shelf (docs/architecture.md):
// the planner part (mcts_planner.h), the plan reader
// (agents/parts/plan_reader.h), the pursuit helpers (pursuit.h) and the
// recovery reflex (recovery.h); the file adds one tracker and its parameter
// table, and registers the controller with its parts.
//
// Tracker (after Hoffmann et al.'s Stanley controller, on the track's frame):
// the path is the centre of the next waypoint's planned lane (before the
// first plan: the grid lane, or `lane`), held while a kart alongside is on
// that side. steer = R_min kappa + (psi + atan(gain e / (v + soft_speed))) /
// steer_angle, clamped to [-1, 1]: kappa the path's curvature (feed-forward),
// psi the heading error to the track's direction, e the lateral error to the
// path; steer_angle is the heading correction a full steer stands for.
// Speed: toward the highest speed from which the kart can still brake
// (brake_margin of the braking limit) to the planned speed at the next
// waypoint and to the grip limit (grip_margin) of the path ahead, capped at
// max_speed, backing off behind a kart close ahead (follow_gap).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "agents/controller.h"
#include "agents/controllers/mcts_planner.h"
#include "agents/controllers/pursuit.h"
#include "agents/controllers/recovery.h"
#include "agents/parts/plan_reader.h"

namespace pitwall {
namespace {

const PartSpec kStanleyPart =
    with_params({"tracker",
                 "stanley",
                 "Stanley steering onto the next waypoint's lane, braking to its planned speed",
                 {{"lane", "grid lane", "lane held before the first plan"},
                  {"gain", "0.5", "lateral error gain k, 1/s"},
                  {"soft_speed", "1", "speed added under the error term, m/s"},
                  {"steer_angle", "1", "heading correction of a full steer, rad"},
                  {"grip_margin", "0.8", "fraction of the lateral limit used"}}},
                pursuit::profile_params({"brake_margin", "speed_gain", "max_speed", "follow_gap"}));

class StanleyTracker : public Tracker {
 public:
  explicit StanleyTracker(ControllerContext& ctx)
      : track_(ctx.track), physics_(ctx.config.physics()), index_(ctx.kart_index) {
    const Params& p = ctx.params;
    lane_ = static_cast<int>(p.integer("lane", -1));
    gain_ = p.number("gain");
    soft_ = p.number("soft_speed");
    steer_angle_ = p.number("steer_angle");
    grip_margin_ = p.number("grip_margin");
    brake_margin_ = p.number("brake_margin");
    speed_gain_ = p.number("speed_gain");
    max_speed_ = std::min(p.number("max_speed", physics_.top_speed()), physics_.top_speed());
    follow_gap_ = p.number("follow_gap");
    if (lane_ >= track_.num_lanes())
      throw ConfigError("mcts-stanley: lane " + std::to_string(lane_) + " does not exist");
    if (!(steer_angle_ > 0.0)) throw ConfigError("mcts-stanley: steer_angle must be positive");
  }

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    const auto& me = state.karts(index_);
    if (lane_ < 0) lane_ = track_.lane_at(me.offset());
    const proto::Waypoint* next = plan ? plan::next_waypoint(plan->waypoints(), me.passed()) : nullptr;
    if (next != nullptr && next->lane() < static_cast<uint32_t>(track_.num_lanes()))
      lane_ = static_cast<int>(next->lane());
    const double offset = pursuit::hold_beside(track_, state, index_, physics_, track_.lane_offset(lane_));
    return Controls{throttle(state, next, offset), steer(me, offset)};
  }

 private:
  double steer(const proto::KartState& me, double offset) const {
    const double v = std::max(me.speed(), 0.0);
    const double psi = std::remainder(track_.heading(me.s()) - me.heading(), 2.0 * std::numbers::pi);
    const double correction = psi + std::atan(gain_ * (offset - me.offset()) / (v + soft_));
    return std::clamp(physics_.min_turn_radius() * curvature(me.s(), offset) + correction / steer_angle_, -1.0, 1.0);
  }

  // Signed curvature of the path at `offset` (positive turning left).
  double curvature(double s, double offset) const {
    const double k = std::remainder(track_.heading(s + 0.5) - track_.heading(s - 0.5), 2.0 * std::numbers::pi);
    return k / (1.0 - k * offset);
  }

  double throttle(const proto::WorldState& state, const proto::Waypoint* next, double offset) const {
    const auto& me = state.karts(index_);
    const double v = std::max(me.speed(), 0.0);
    const double brake = brake_margin_ * physics_.max_brake();
    const double reach = v * v / (2.0 * brake) + 6.0;
    double target = pursuit::grip_limited_speed(
        track_, me.s(), [offset](double) { return offset; }, grip_margin_ * me.lateral_limit(), brake, max_speed_,
        reach);
    if (next != nullptr) {
      const double x = track_.forward_distance(me.s(), track_.checkpoint(static_cast<int>(next->checkpoint())).s);
      target = std::min(target, std::sqrt(next->speed() * next->speed() + 2.0 * brake * x));
    }
    target = pursuit::follow_limit(track_, state, index_, physics_, follow_gap_, target, offset);
    return pursuit::throttle_to(me.speed(), target, speed_gain_);
  }

  const Track& track_;
  proto::Physics physics_;
  int index_;
  int lane_;
  double gain_, soft_, steer_angle_, grip_margin_, brake_margin_, speed_gain_, max_speed_, follow_gap_;
};

const RegisterController reg(
    {"mcts-stanley",
     "MCTS tactical planner + Stanley steering onto its planned lanes (the newcomer's example)",
     {&kMctsPlannerPart, &kStanleyPart, &kRecoveryPart}},
    [](ControllerContext& ctx) {
      Controller c;
      c.planner = std::make_unique<MctsPlanner>(ctx, "mcts-stanley");
      c.tracker = wear_recovery(ctx, std::make_unique<StanleyTracker>(ctx));
      return c;
    });

}  // namespace
}  // namespace pitwall
