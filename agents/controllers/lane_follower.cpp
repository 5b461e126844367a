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
// Parameters: lane_follower_part() below.
#include <algorithm>
#include <cmath>

#include "agents/controllers/lane_follower.h"
#include "agents/controllers/pursuit.h"

namespace pitwall {
namespace {

class LaneFollower : public Tracker {
 public:
  explicit LaneFollower(ControllerContext& ctx)
      : track_(ctx.track), physics_(ctx.config.physics()), index_(ctx.kart_index) {
    lane_ = static_cast<int>(ctx.params.integer("lane", -1));
    grip_margin_ = ctx.params.number("grip_margin");
    brake_margin_ = ctx.params.number("brake_margin");
    lookahead_base_ = ctx.params.number("lookahead_base");
    lookahead_gain_ = ctx.params.number("lookahead_gain");
    speed_gain_ = ctx.params.number("speed_gain");
    max_speed_ = std::min(ctx.params.number("max_speed", physics_.top_speed()), physics_.top_speed());
    follow_gap_ = ctx.params.number("follow_gap");
    if (lane_ >= track_.num_lanes())
      throw ConfigError("lane-follower: lane " + std::to_string(lane_) + " does not exist");
  }

  Controls control(const proto::WorldState& state, const proto::Plan*) override {
    const auto& me = state.karts(index_);
    if (lane_ < 0) lane_ = track_.lane_at(me.offset());
    const double offset = track_.lane_offset(lane_);
    if (profile_.empty() || std::abs(me.lateral_limit() - profile_limit_) > 0.2)
      build_profile(offset, me.lateral_limit());

    const double v = me.speed();
    const double s = me.s();
    // Pure pursuit.
    const double lookahead = lookahead_base_ + lookahead_gain_ * std::max(v, 0.0);
    const Eigen::Vector2d target = track_.point(s + lookahead, offset);
    const Eigen::Vector2d rel = target - Eigen::Vector2d(me.x(), me.y());
    const double alpha = std::atan2(rel.y(), rel.x()) - me.heading();
    const double curvature = 2.0 * std::sin(alpha) / std::max(rel.norm(), 0.5);
    Controls cmd;
    cmd.steer = std::clamp(curvature * physics_.min_turn_radius(), -1.0, 1.0);

    // Speed: the profile, and not faster than a kart close ahead in our corridor.
    double target_speed = profile_at(s);
    for (int j = 0; j < state.karts_size(); ++j) {
      if (j == index_) continue;
      const auto& other = state.karts(j);
      if (other.finished() || other.dnf()) continue;
      const double ahead = track_.forward_distance(s, other.s());
      if (ahead > 0.0 && ahead < follow_gap_ + physics_.length() &&
          std::abs(other.offset() - me.offset()) < physics_.width() + 0.6) {
        const double room = ahead - physics_.length() - 1.0;
        target_speed = std::min(target_speed, std::max(0.0, other.speed() + 0.5 * room));
      }
    }
    cmd.throttle = std::clamp(speed_gain_ * (target_speed - v), -1.0, 1.0);
    return cmd;
  }

 private:
  void build_profile(double offset, double lateral_limit) {
    profile_limit_ = lateral_limit;
    const int n = std::max(8, static_cast<int>(std::ceil(track_.length() / kStep)));
    step_ = track_.length() / n;
    profile_.assign(static_cast<size_t>(n), max_speed_);
    const double a_lat = grip_margin_ * lateral_limit;
    for (int i = 0; i < n; ++i) {
      const double s = i * step_;
      // Look at the curvature over the kart's length so a corner entry counts.
      double kappa = 0.0;
      for (double ds = -1.0; ds <= 1.0; ds += 0.5) {
        const double r = track_.radius_at(s + ds, offset);
        if (r > 0.0) kappa = std::max(kappa, 1.0 / r);
      }
      if (kappa > 0.0) profile_[static_cast<size_t>(i)] = std::min(max_speed_, std::sqrt(a_lat / kappa));
    }
    const double b = brake_margin_ * physics_.max_brake();
    for (int pass = 0; pass < 2; ++pass)
      for (int i = n - 1; i >= 0; --i) {
        const double next = profile_[static_cast<size_t>((i + 1) % n)];
        auto& v = profile_[static_cast<size_t>(i)];
        v = std::min(v, std::sqrt(next * next + 2.0 * b * step_));
      }
  }

  double profile_at(double s) const {
    const int n = static_cast<int>(profile_.size());
    const double x = track_.wrap(s) / step_;
    const int i = static_cast<int>(x) % n;
    const double f = x - std::floor(x);
    return (1.0 - f) * profile_[static_cast<size_t>(i)] + f * profile_[static_cast<size_t>((i + 1) % n)];
  }

  static constexpr double kStep = 0.5;
  const Track& track_;
  proto::Physics physics_;
  int index_;
  int lane_;
  double grip_margin_, brake_margin_, lookahead_base_, lookahead_gain_, speed_gain_, max_speed_, follow_gap_;
  std::vector<double> profile_;
  double profile_limit_ = 0.0;
  double step_ = kStep;
};

const RegisterController reg({"lane-follower",
                              "pure pursuit along one lane with a curvature speed profile",
                              {&lane_follower_part()}},
                             [](ControllerContext& ctx) {
                               Controller c;
                               c.tracker = make_lane_follower(ctx);
                               return c;
                             });

}  // namespace

const PartSpec& lane_follower_part() {
  static const PartSpec part = [] {
    PartSpec p{"tracker",
               "lane-pursuit",
               "pure pursuit along one lane, a curvature speed profile, backing off behind a kart",
               {{"lane", "grid lane", "lane id to follow"}}};
    const auto& profile = pursuit::profile_params();
    p.params.insert(p.params.end(), profile.begin(), profile.end());
    return p;
  }();
  return part;
}

std::unique_ptr<Tracker> make_lane_follower(ControllerContext& ctx) { return std::make_unique<LaneFollower>(ctx); }

std::unique_ptr<Tracker> make_lane_follower(const Track& track, const proto::RaceConfig& config, int kart_index,
                                            const google::protobuf::Map<std::string, std::string>& params,
                                            const std::string& owner) {
  const Params p(params, owner, {&lane_follower_part()});
  ControllerContext ctx{track, config, config.karts(kart_index), kart_index, p};
  return make_lane_follower(ctx);
}

}  // namespace pitwall
