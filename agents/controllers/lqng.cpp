// fixed-lqng and mcts-lqng: the paper's LQ Nash game low-level controller
// (agents/lq_game/racing_lq.h), on the racing line or on MCTS waypoints.
//
// Every state message (or every `solve_every` messages; the command is held
// in between) the tracker builds one game kart per running kart and solves
// the game around the ego (karts within `radius` m take part):
//
//  fixed-lqng  waypoint of every kart = the racing-line point `lookahead`
//              = lookahead_base + lookahead_gain * v metres ahead of it
//              (centre-line arc length) and the racing line's speed there,
//              i.e. the others are assumed to drive the racing line too (the
//              one thing a fixed-line controller knows about them).
//  mcts-lqng   the ego's waypoint is the point `lookahead` ahead at the
//              lateral offset of the planned lane of its next planned
//              checkpoint, speed = planned speed + plan_speed_bonus (4, the
//              authors' value) at that checkpoint (before it: the speed
//              from which it brakes to that there, at most the top speed);
//              when the plan chose the racing line there, fixed-lqng's
//              waypoint and speed capped by that; the others' come from their
//              predicted moves in the plan (Plan.others), or the racing line
//              when the plan has none for them. Without a plan in force (the
//              first planner period) it drives like fixed-lqng, and so it
//              does while it wears the plan gate (plan_gate.h) with no rival
//              ahead within plan_gap (15 m): the plan is for a pass.
//
// Speed targets are capped by what the path allows (reference construction,
// not part of the game): the racing-line profile rebuilt at grip_margin of
// the current lateral limit and brake_margin of the braking limit (mcts-lqng
// on a lane: the grip limit of that lane's curvature over the next
// `grip_reach` metres, braking to it at brake_margin), and the lane
// follower's rule behind a kart close ahead in the ego's corridor (within
// follow_gap m): its speed + 0.5 (room left). On a planned lane the grip
// limit is the tighter of the planned lane's and the current offset's (a lane
// change towards the inside of a corner runs on a tighter arc).
//
// Wall guard (the game has no track bounds: the paper drops them): when the
// kart's side is within wall_guard (1 m) of a wall, a yaw-rate deviation of
// the game from its pure-pursuit reference towards that wall (the separation
// term pushing it out) is not applied.
//
// Lane guard: both trackers wear it (agents/controllers/lane_guard.h): at the
// lane-change limit on a straight a steer across the lane's edge is clamped
// to the steer back to the lane centre. In a pack the separation term pushed
// karts across lane boundaries the plan kept, illegal changes the planner
// never proposed, and fixed-lqng's karts off their racing line (5.15 illegal
// changes per kart per race in the held-out tournament without it, none
// alone).
//
// Parts: the racing line (sources.h), mcts-lqng's planner is the shared
// tactical planner (mcts_planner.h), the others' targets come from the plan
// reader (agents/parts/plan_reader.h); the tracker's parameters are
// kLqngPart below (the game's own defaults from lq_game::Options).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

#include "agents/controller.h"
#include "agents/lq_game/racing_lq.h"
#include "agents/parts/lane_guard.h"
#include "agents/parts/plan_reader.h"
#include "agents/controllers/lane_guard.h"
#include "agents/controllers/mcts_planner.h"
#include "agents/controllers/plan_gate.h"
#include "agents/controllers/pursuit.h"
#include "agents/controllers/sources.h"
#include "common/raceline.h"

namespace pitwall {
namespace {

enum class Mode { Fixed, Planned };

// The table, its defaults those of the LQ game.
PartSpec lqng_spec(const lq_game::Options& o) {
  const lq_game::Weights& w = o.weights;
  const PartSpec own{"tracker",
                     "lqng",
                     "the paper's LQ Nash game low level around the ego, on the racing line or the plan's waypoints",
                     {{"grip_reach", "30", "planned lane: grip limit over this far ahead, m"},
                      {"plan_speed_bonus", "4", "planned speed + this, m/s (the authors' value)"},
                      {"wall_guard", "1", "no push towards a wall this close to the kart's side, m"},
                      {"solve_every", "1", "solve every this many state messages (hold between)"},
                      {"steps", num(o.steps), "game horizon, steps"},
                      {"dt", num(o.dt), "game step, s"},
                      {"radius", num(o.radius), "karts within this distance are in the game, m"},
                      {"max_players", num(o.max_players), "ego + the nearest others"},
                      {"separation_scale", num(o.separation_scale), "separation weight scale, m"},
                      {"speed_gain", num(o.speed_gain), "k_v of the reference acceleration, 1/s"},
                      {"rho1", num(w.rho1), "own waypoint distance"},
                      {"rho2", num(w.rho2), "own speed error"},
                      {"rho3", num(w.rho3), "own heading error"},
                      {"rho4", num(w.rho4), "teammates' waypoint distance (help)"},
                      {"rho5", num(w.rho5), "opponents' waypoint distance (hinder)"},
                      {"rho6", num(w.rho6), "separation from every other kart"},
                      {"r_accel", num(w.r_accel), "acceleration effort"},
                      {"r_yaw", num(w.r_yaw), "yaw-rate effort"}}};
  return with_params(
      own, pursuit::profile_params({"lookahead_base", "lookahead_gain", "grip_margin", "brake_margin", "follow_gap"}));
}

const PartSpec kLqngPart = lqng_spec({});

lq_game::Options game_options(ControllerContext& ctx) {
  lq_game::Options o;
  const auto& ph = ctx.config.physics();
  const Params& p = ctx.params;
  o.steps = static_cast<int>(p.integer("steps"));
  o.dt = p.number("dt");
  o.radius = p.number("radius");
  o.max_players = static_cast<int>(p.integer("max_players"));
  o.separation_scale = p.number("separation_scale");
  o.speed_gain = p.number("speed_gain");
  o.max_accel = ph.max_accel();
  o.max_brake = ph.max_brake();
  o.min_turn_radius = ph.min_turn_radius();
  auto& w = o.weights;
  w.rho1 = p.number("rho1");
  w.rho2 = p.number("rho2");
  w.rho3 = p.number("rho3");
  w.rho4 = p.number("rho4");
  w.rho5 = p.number("rho5");
  w.rho6 = p.number("rho6");
  w.r_accel = p.number("r_accel");
  w.r_yaw = p.number("r_yaw");
  if (o.steps < 1) throw ConfigError("lqng: steps must be at least 1");
  if (!(o.dt > 0.0)) throw ConfigError("lqng: dt must be positive");
  if (o.max_players < 1) throw ConfigError("lqng: max_players must be at least 1");
  return o;
}

class LqngTracker : public Tracker {
 public:
  // `line`: the controller's racing line, read once and shared with its lane guard.
  LqngTracker(ControllerContext& ctx, Mode mode, RacingLine line)
      : track_(ctx.track),
        physics_(ctx.config.physics()),
        index_(ctx.kart_index),
        mode_(mode),
        game_(game_options(ctx)),
        line_(std::move(line)) {
    const Params& p = ctx.params;
    lookahead_base_ = p.number("lookahead_base");
    lookahead_gain_ = p.number("lookahead_gain");
    grip_margin_ = p.number("grip_margin");
    brake_margin_ = p.number("brake_margin");
    follow_gap_ = p.number("follow_gap");
    grip_reach_ = p.number("grip_reach");
    plan_bonus_ = p.number("plan_speed_bonus");
    wall_guard_ = p.number("wall_guard");
    solve_every_ = static_cast<int>(p.integer("solve_every"));
    if (solve_every_ < 1) throw ConfigError("lqng: solve_every must be at least 1");
    karts_.resize(static_cast<size_t>(ctx.config.karts_size()));
    for (int i = 0; i < ctx.config.karts_size(); ++i)
      karts_[static_cast<size_t>(i)].team = static_cast<int>(ctx.config.karts(i).team());
    distances_ = line_.distances();
    curvature_.resize(static_cast<size_t>(line_.size()));
    const int n = line_.size();
    // Curvature over the kart's length counts (corner entry): max over +-1 station.
    for (int i = 0; i < n; ++i)
      curvature_[static_cast<size_t>(i)] =
          std::max({std::abs(line_.station(i - 1).curvature), std::abs(line_.station(i).curvature),
                    std::abs(line_.station(i + 1).curvature)});
  }

  ~LqngTracker() override {
    spdlog::info("{} kart index {}: {} LQ games solved, {} stage Hessians regularised",
                 mode_ == Mode::Fixed ? "fixed-lqng" : "mcts-lqng", index_, solves_, game_.total_regularisations());
  }

  Controls control(const proto::WorldState& state, const proto::Plan* plan) override {
    const auto& me = state.karts(index_);
    if (count_++ % solve_every_ != 0) return last_;
    ++solves_;
    if (profile_.empty() || std::abs(me.lateral_limit() - profile_limit_) > 0.2) build_profile(me.lateral_limit());

    const int n = std::min(state.karts_size(), static_cast<int>(karts_.size()));
    for (int j = 0; j < n; ++j) {
      const auto& ks = state.karts(j);
      lq_game::Kart& k = karts_[static_cast<size_t>(j)];
      k.x = ks.x();
      k.y = ks.y();
      k.v = ks.speed();
      k.heading = ks.heading();
      k.active = !ks.finished() && !ks.dnf();
      const double look = lookahead_base_ + lookahead_gain_ * std::max(ks.speed(), 0.0);
      bool planned = false;
      if (mode_ == Mode::Planned && plan != nullptr) planned = planned_target(ks, j, *plan, look, k);
      if (!planned) {
        const Eigen::Vector2d g = line_.point_at(ks.s() + look);
        k.target_x = g.x();
        k.target_y = g.y();
        k.target_speed = profile_at(ks.s() + 1.0);
      }
    }
    lq_game::Kart& ego = karts_[static_cast<size_t>(index_)];
    ego.target_speed = follow_limit(state, ego.target_speed);
    const lq_game::Result r = game_.solve(karts_, index_);
    // Wall guard: the game has no track bounds (the paper drops them), so a
    // push from the separation term towards a wall that is already within
    // wall_guard of the kart's side is not applied (the reference's own yaw
    // rate is kept).
    double yaw = r.yaw_rate;
    const double edge = track_.width() / 2.0 - physics_.width() / 2.0 - wall_guard_;
    if ((me.offset() > edge && yaw > r.yaw_ref) || (me.offset() < -edge && yaw < r.yaw_ref)) yaw = r.yaw_ref;
    const Controls c = lq_game::to_command(r.accel, yaw, me.speed(), game_.options());
    last_ = Controls{c.throttle, c.steer};
    return last_;
  }

 private:
  // Target of kart j from the plan (ego: plan.waypoints; others: plan.others).
  bool planned_target(const proto::KartState& ks, int j, const proto::Plan& plan, double look, lq_game::Kart& k) {
    const plan::Waypoints* wps = j == index_ ? &plan.waypoints() : plan::waypoints_of(plan, ks.kart());
    const proto::Waypoint* wp = wps != nullptr ? plan::next_waypoint(*wps, ks.passed()) : nullptr;
    if (wp == nullptr || wp->lane() >= static_cast<uint32_t>(track_.num_lanes())) return false;
    // The planned speed holds at the checkpoint: before it, the speed from
    // which the kart brakes (brake_margin) to it there.
    const double to_go =
        std::max(0.0, track_.forward_distance(ks.s(), track_.checkpoint(static_cast<int>(wp->checkpoint())).s));
    const double at_cp = wp->speed() + plan_bonus_;
    const double wanted =
        std::min(std::sqrt(at_cp * at_cp + 2.0 * brake_margin_ * physics_.max_brake() * to_go), physics_.top_speed());
    if (wp->racing_line()) {
      // On the racing line: fixed-lqng's reference, capped by the planned speed.
      const Eigen::Vector2d g = line_.point_at(ks.s() + look);
      k.target_x = g.x();
      k.target_y = g.y();
      k.target_speed = std::min(wanted, profile_at(ks.s() + 1.0));
      // Still on the way to the line (more than a metre off it): the grip
      // limit of the path at the kart's own offset too.
      if (std::abs(ks.offset() - line_.offset_at(ks.s())) > 1.0)
        k.target_speed = std::min(k.target_speed, lane_grip_speed(ks.s(), ks.offset(), ks.lateral_limit()));
      return true;
    }
    const double offset = plan::target_offset(*wp, track_);
    const Eigen::Vector2d g = track_.point(ks.s() + look, offset);
    k.target_x = g.x();
    k.target_y = g.y();
    // Grip limit of the tighter of the two paths (planned lane, current offset): a lane
    // change towards the inside of a corner runs on a tighter arc than either lane.
    k.target_speed = std::min({wanted, lane_grip_speed(ks.s(), offset, ks.lateral_limit()),
                               lane_grip_speed(ks.s(), ks.offset(), ks.lateral_limit())});
    return true;
  }

  // Highest speed from which the kart can still brake (brake_margin) to the
  // grip limit (grip_margin) of every point of the lane ahead within grip_reach.
  double lane_grip_speed(double s, double offset, double lateral_limit) const {
    const double a_lat = grip_margin_ * lateral_limit, b = brake_margin_ * physics_.max_brake();
    double v = physics_.top_speed();
    for (double x = 0.0; x <= grip_reach_; x += 1.0) {
      double kappa = 0.0;
      for (double dx = -1.0; dx <= 1.0; dx += 1.0) {
        const double r = track_.radius_at(s + x + dx, offset);
        if (r > 0.0) kappa = std::max(kappa, 1.0 / r);
      }
      if (kappa > 0.0) v = std::min(v, std::sqrt(a_lat / kappa + 2.0 * b * x));
    }
    return v;
  }

  // Not faster than a kart close ahead in our corridor (the lane follower's rule).
  double follow_limit(const proto::WorldState& state, double target) const {
    const auto& me = state.karts(index_);
    for (int j = 0; j < state.karts_size(); ++j) {
      if (j == index_) continue;
      const auto& other = state.karts(j);
      if (other.finished() || other.dnf()) continue;
      const double ahead = track_.forward_distance(me.s(), other.s());
      if (ahead > 0.0 && ahead < follow_gap_ + physics_.length() &&
          std::abs(other.offset() - me.offset()) < physics_.width() + 0.6) {
        const double room = ahead - physics_.length() - 1.0;
        target = std::min(target, std::max(0.0, other.speed() + 0.5 * room));
      }
    }
    return target;
  }

  void build_profile(double lateral_limit) {
    profile_limit_ = lateral_limit;
    profile_ = speed_profile(curvature_, distances_, grip_margin_ * lateral_limit, physics_.max_accel(),
                             brake_margin_ * physics_.max_brake(), physics_.top_speed());
  }

  double profile_at(double s) const {
    const int n = static_cast<int>(profile_.size());
    const double x = track_.wrap(s) / line_.spacing();
    const int i = static_cast<int>(x) % n;
    const double f = x - std::floor(x);
    return (1.0 - f) * profile_[static_cast<size_t>(i)] + f * profile_[static_cast<size_t>((i + 1) % n)];
  }

  const Track& track_;
  proto::Physics physics_;
  int index_;
  Mode mode_;
  lq_game::RacingGame game_;
  RacingLine line_;
  std::vector<double> distances_, curvature_, profile_;
  double profile_limit_ = 0.0;
  double lookahead_base_, lookahead_gain_, grip_margin_, brake_margin_, follow_gap_, grip_reach_, plan_bonus_,
      wall_guard_;
  int solve_every_ = 1;
  long count_ = 0;
  long solves_ = 0;
  Controls last_;
  std::vector<lq_game::Kart> karts_;
};

const RegisterController reg_fixed({"fixed-lqng",
                                    "LQ Nash game low level on the precomputed racing line",
                                    {&kLqngPart, &kRacingLinePart, &kLaneGuardPart}},
                                   [](ControllerContext& ctx) {
                                     Controller c;
                                     const RacingLine line = racing_line_for(ctx, "fixed-lqng");
                                     c.tracker = wear_lane_guard(
                                         ctx, std::make_unique<LqngTracker>(ctx, Mode::Fixed, line), line);
                                     return c;
                                   });

const RegisterController reg_mcts({"mcts-lqng",
                                   "MCTS tactical planner + LQ Nash game low level on its waypoints",
                                   {&kMctsPlannerPart, &kLqngPart, &kRacingLinePart, &kPlanGatePart, &kLaneGuardPart}},
                                  [](ControllerContext& ctx) {
                                    Controller c;
                                    c.planner = std::make_unique<MctsPlanner>(ctx, "mcts-lqng");
                                    // The gate outside the guard: without the plan, the guard reads the line.
                                    const RacingLine line = racing_line_for(ctx, "mcts-lqng");
                                    auto guarded = wear_lane_guard(
                                        ctx, std::make_unique<LqngTracker>(ctx, Mode::Planned, line), line);
                                    c.tracker = wear_plan_gate(ctx, std::move(guarded));
                                    return c;
                                  });

}  // namespace
}  // namespace pitwall
