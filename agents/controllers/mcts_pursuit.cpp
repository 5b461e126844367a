// mcts-pursuit: the paper's high-level tactical planner (the discrete racing
// game solved by max^n MCTS, agents/racing_game + agents/mcts) over a
// waypoint-tracking low level.
//
// Planner: builds the game from the state (make_game: the ego, the karts
// within `others_checkpoints` checkpoints, horizon `horizon` checkpoints),
// searches it and publishes the ego's target lane and speed at each coming
// checkpoint with positions and predicted arrival times, plus the predicted
// best responses of the others. Budget: `iterations` in lockstep (the seed is
// `seed` mixed with the state's tick, so plans are deterministic);
// `time_budget_s` of wall time in real time.
//
// Tracker: pure pursuit toward the planned lanes: the lateral offset is
// blended linearly from the lane at the last checkpoint to the planned lane
// at the next one over the first `blend_fraction` of each section (so the
// kart is in the lane when the referee reads it at the checkpoint), the
// pursuit point `lookahead_base + lookahead_gain * v` ahead. Speed: toward the
// highest speed from which the kart can still brake (brake_margin *
// max_brake) to the planned speed at every coming checkpoint and to the grip
// limit sqrt(grip_margin * lateral_limit / kappa) of the blended path ahead
// (never above the curvature limit), capped at max_speed, and backing off
// behind a kart close ahead in its corridor (follow_gap; the corridor spans
// its offset and the one it steers to). A lane change is held while a kart
// alongside is on that side. It keeps driving
// on the last plan once its waypoints run out (last planned lane); before the
// first plan it holds its grid lane (or `lane`) like a lane follower.
//
// Parameters: kMctsPlannerPart (mcts_planner.h) and kWaypointPursuitPart below.
#include <algorithm>
#include <cmath>
#include <vector>

#include "agents/controller.h"
#include "agents/controllers/pursuit.h"
#include "agents/controllers/mcts_planner.h"
#include "agents/parts/plan_reader.h"

namespace pitwall {
namespace {

class WaypointTracker : public Tracker {
 public:
  explicit WaypointTracker(ControllerContext& ctx)
      : track_(ctx.track),
        physics_(ctx.config.physics()),
        index_(ctx.kart_index),
        hold_lane_(static_cast<int>(ctx.params.integer("lane", -1))),
        blend_(ctx.params.number("blend_fraction")),
        profile_(pursuit::Profile::read(ctx.params, physics_)) {
    if (hold_lane_ >= track_.num_lanes())
      throw ConfigError("mcts-pursuit: lane " + std::to_string(hold_lane_) + " does not exist");
    if (!(blend_ > 0.0 && blend_ <= 1.0)) throw ConfigError("mcts-pursuit: blend_fraction must be in (0, 1]");
  }

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    const auto& me = state.karts(index_);
    if (hold_lane_ < 0) hold_lane_ = track_.lane_at(me.offset());
    if (plan && plan->waypoints_size() > 0 && (!have_plan_ || plan->tick() != plan_.tick())) {
      plan_ = *plan;
      have_plan_ = true;
    }
    build_knots(me);

    const double v = me.speed();
    const double brake = profile_.brake(physics_);
    Controls cmd;
    const double lookahead = profile_.lookahead(v);
    const double aim = pursuit::hold_beside(track_, state, index_, physics_, offset_at(lookahead));
    cmd.steer = pursuit::steer_to(me, track_.point(me.s() + lookahead, aim), physics_.min_turn_radius());

    const double reach = std::max(v, 0.0) * std::max(v, 0.0) / (2.0 * brake) + 6.0;
    double target = pursuit::grip_limited_speed(
        track_, me.s(), [this](double x) { return offset_at(x); }, profile_.grip_margin * me.lateral_limit(), brake,
        profile_.max_speed, reach);
    for (const Knot& k : knots_)
      if (k.x > 0.0 && k.speed >= 0.0) target = std::min(target, std::sqrt(k.speed * k.speed + 2.0 * brake * k.x));
    target = pursuit::follow_limit(track_, state, index_, physics_, profile_.follow_gap, target, aim);
    cmd.throttle = pursuit::throttle_to(v, target, profile_.speed_gain);
    return cmd;
  }

 private:
  struct Knot {
    double x;       // metres ahead of the kart along the centre line (<= 0: behind)
    double offset;  // lateral target at that checkpoint
    double speed;   // planned speed there, < 0 if none
  };

  void build_knots(const proto::KartState& me) {
    knots_.clear();
    const int cp = static_cast<int>(me.checkpoint());
    double start_offset = plan::lane_offset(track_, me.lane());
    if (!have_plan_) start_offset = track_.lane_offset(hold_lane_);
    if (const proto::Waypoint* w = plan::waypoint_at(plan_.waypoints(), me.passed()))
      start_offset = plan::target_offset(*w, track_);
    knots_.push_back({-track_.forward_distance(track_.checkpoint(cp).s, me.s()), start_offset, -1.0});
    double x = 0.0;
    double prev_s = me.s();
    // The coming passages in order, up to the end of the plan or a gap in it.
    for (uint32_t p = me.passed() + 1;; ++p) {
      const proto::Waypoint* w = plan::waypoint_at(plan_.waypoints(), p);
      if (w == nullptr) break;
      const double s = track_.checkpoint(static_cast<int>(w->checkpoint())).s;
      x += track_.forward_distance(prev_s, s);
      prev_s = s;
      knots_.push_back({x, plan::target_offset(*w, track_), w->speed()});
    }
  }

  double offset_at(double x) const {
    if (x <= knots_.front().x || knots_.size() == 1) return knots_.front().offset;
    for (size_t j = 1; j < knots_.size(); ++j) {
      if (x < knots_[j].x) {
        const Knot& a = knots_[j - 1];
        const Knot& b = knots_[j];
        const double f = std::clamp((x - a.x) / (blend_ * (b.x - a.x)), 0.0, 1.0);
        return a.offset + f * (b.offset - a.offset);
      }
    }
    return knots_.back().offset;
  }

  const Track& track_;
  proto::Physics physics_;
  int index_;
  int hold_lane_;
  double blend_;
  pursuit::Profile profile_;
  proto::Plan plan_;  // the last plan with waypoints
  std::vector<Knot> knots_;
  bool have_plan_ = false;
};

const PartSpec kWaypointPursuitPart = with_params(
    {"tracker",
     "waypoint-pursuit",
     "pure pursuit toward the planned lanes, braking to the planned speeds and the grip limit",
     {{"lane", "grid lane", "lane held before the first plan"},
      {"blend_fraction", "0.5", "share of a section over which the offset moves to the next planned lane"}}},
    pursuit::profile_params());

const RegisterController reg({"mcts-pursuit",
                              "MCTS tactical planner (the paper's discrete racing game) + waypoint pure pursuit",
                              {&kMctsPlannerPart, &kWaypointPursuitPart}},
                             [](ControllerContext& ctx) {
                               Controller c;
                               c.planner = std::make_unique<MctsPlanner>(ctx, "mcts-pursuit");
                               c.tracker = std::make_unique<WaypointTracker>(ctx);
                               return c;
                             });

}  // namespace
}  // namespace pitwall
