// lane-follower: pure pursuit along one lane with a curvature speed profile.
//
// Path: the lane centre (offset o) of the track. Speed profile: at every
// 0.5 m of the lane, v <= min(top speed, sqrt(grip_margin * a_lat / |kappa|)),
// where kappa is the lane's curvature and a_lat the kart's current lateral
// limit (it falls with tyre wear, so the profile is rebuilt when the limit
// moves); then a backward pass v_i <= sqrt(v_{i+1}^2 + 2 b ds) with b a
// fraction of the braking limit, run around the loop twice so it wraps.
// Steering: pure pursuit to the lane point lookahead = base + gain * v ahead,
// curvature 2 sin(alpha) / lookahead, steer = curvature * min_turn_radius.
// Speed: proportional throttle towards the profile speed, and it backs off
// behind a kart ahead in its corridor instead of hitting it.
// Parameters: kLaneFollowerPart below.
#include <algorithm>
#include <cmath>

#include "agents/controllers/lane_follower.h"
#include "agents/controllers/pursuit.h"

namespace pitwall {
namespace {

class LaneFollower : public Tracker {
 public:
  explicit LaneFollower(ControllerContext& ctx)
      : track_(ctx.track),
        physics_(ctx.config.physics()),
        index_(ctx.kart_index),
        lane_(pursuit::held_lane(ctx.params, track_, "lane-follower")),
        profile_(pursuit::Profile::read(ctx.params, physics_)) {}

  Controls control(const proto::WorldState& state, const proto::Plan*) override {
    const auto& me = state.karts(index_);
    if (lane_ < 0) lane_ = track_.lane_at(me.offset());
    const double offset = track_.lane_offset(lane_);
    if (speeds_.empty() || std::abs(me.lateral_limit() - speeds_limit_) > 0.2)
      build_speed_profile(offset, me.lateral_limit());

    const double v = me.speed();
    Controls cmd;
    cmd.steer = pursuit::steer_to(me, track_.point(me.s() + profile_.lookahead(v), offset), physics_.min_turn_radius());
    // Speed: the profile, and not faster than a kart close ahead in our corridor.
    const double target =
        pursuit::follow_limit(track_, state, index_, physics_, profile_.follow_gap, speed_profile_at(me.s()));
    cmd.throttle = pursuit::throttle_to(v, target, profile_.speed_gain);
    return cmd;
  }

 private:
  void build_speed_profile(double offset, double lateral_limit) {
    speeds_limit_ = lateral_limit;
    const int n = std::max(8, static_cast<int>(std::ceil(track_.length() / kStep)));
    step_ = track_.length() / n;
    speeds_.assign(static_cast<size_t>(n), profile_.max_speed);
    const double a_lat = profile_.grip_margin * lateral_limit;
    for (int i = 0; i < n; ++i) {
      const double s = i * step_;
      // Look at the curvature over the kart's length so a corner entry counts.
      double kappa = 0.0;
      for (double ds = -1.0; ds <= 1.0; ds += 0.5) {
        const double r = track_.radius_at(s + ds, offset);
        if (r > 0.0) kappa = std::max(kappa, 1.0 / r);
      }
      if (kappa > 0.0) speeds_[static_cast<size_t>(i)] = std::min(profile_.max_speed, std::sqrt(a_lat / kappa));
    }
    const double b = profile_.brake(physics_);
    for (int pass = 0; pass < 2; ++pass)
      for (int i = n - 1; i >= 0; --i) {
        const double next = speeds_[static_cast<size_t>((i + 1) % n)];
        auto& v = speeds_[static_cast<size_t>(i)];
        v = std::min(v, std::sqrt(next * next + 2.0 * b * step_));
      }
  }

  double speed_profile_at(double s) const {
    const int n = static_cast<int>(speeds_.size());
    const double x = track_.wrap(s) / step_;
    if (!(x >= 0.0 && x < n)) return speeds_.front();  // NaN, or a rounding at the wrap: never an index from it
    const int i = static_cast<int>(x) % n;
    const double f = x - std::floor(x);
    return (1.0 - f) * speeds_[static_cast<size_t>(i)] + f * speeds_[static_cast<size_t>((i + 1) % n)];
  }

  static constexpr double kStep = 0.5;
  const Track& track_;
  proto::Physics physics_;
  int index_;
  int lane_;
  pursuit::Profile profile_;
  std::vector<double> speeds_;  // the speed profile, every step_ metres of the lane
  double speeds_limit_ = 0.0;   // the lateral limit it was built for
  double step_ = kStep;
};

const RegisterController reg({"lane-follower",
                              "pure pursuit along one lane with a curvature speed profile",
                              {&kLaneFollowerPart}},
                             [](ControllerContext& ctx) {
                               Controller c;
                               c.tracker = make_lane_follower(ctx);
                               return c;
                             });

}  // namespace

const PartSpec kLaneFollowerPart =
    with_params({"tracker",
                 "lane-pursuit",
                 "pure pursuit along one lane, a curvature speed profile, backing off behind a kart",
                 {{"lane", "grid lane", "lane id to follow"}}},
                pursuit::profile_params());

std::unique_ptr<Tracker> make_lane_follower(ControllerContext& ctx) { return std::make_unique<LaneFollower>(ctx); }

std::unique_ptr<Tracker> make_lane_follower(const Track& track, const proto::RaceConfig& config, int kart_index,
                                            const google::protobuf::Map<std::string, std::string>& params,
                                            const std::string& owner) {
  const Params p(params, owner, {&kLaneFollowerPart});
  ControllerContext ctx{track, config, config.karts(kart_index), kart_index, p};
  return make_lane_follower(ctx);
}

}  // namespace pitwall
