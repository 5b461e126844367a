#include "agents/policy/observation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/rules.h"

namespace pitwall {
namespace {

// Ray against an oriented box (slab test in the box frame); distance or -1.
double ray_box(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Eigen::Vector2d& centre, double heading,
               double half_l, double half_w) {
  const double c = std::cos(heading), s = std::sin(heading);
  const Eigen::Vector2d rel = o - centre;
  const double ox = c * rel.x() + s * rel.y(), oy = -s * rel.x() + c * rel.y();
  const double dx = c * d.x() + s * d.y(), dy = -s * d.x() + c * d.y();
  double t0 = -1e300, t1 = 1e300;
  for (const auto [p, v, h] : {std::array<double, 3>{ox, dx, half_l}, std::array<double, 3>{oy, dy, half_w}}) {
    if (std::abs(v) < 1e-12) {
      if (std::abs(p) > h) return -1.0;
      continue;
    }
    double a = (-h - p) / v, b = (h - p) / v;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t1 < 0) return -1.0;
  return std::max(t0, 0.0);
}

void own_values(const Track& track, const proto::RaceConfig& config, const proto::KartState& k, float* out) {
  const double vmax = config.physics().top_speed();
  const int L = lane_change_limit(track, config);
  const double total = static_cast<double>(config.laps()) * track.num_checkpoints();
  out[0] = static_cast<float>(k.speed() / vmax);
  out[1] = k.throttle() > 0.0 ? 1.0f : 0.0f;
  out[2] = static_cast<float>(track.num_lanes() > 1 ? static_cast<double>(k.lane()) / (track.num_lanes() - 1) : 0.0);
  out[3] = static_cast<float>(L > 0 ? static_cast<double>(k.lane_changes()) / L : 0.0);
  out[4] = (k.finished() || k.dnf()) ? 0.0f : 1.0f;
  out[5] = static_cast<float>(std::min(1.0, k.passed() / total));
  out[6] = k.on_straight() ? 1.0f : 0.0f;
  out[7] = static_cast<float>(k.wear());
}

// A world point in the ego frame, scaled by range.
Eigen::Vector2d ego_frame(const proto::KartState& ego, const Eigen::Vector2d& p, double range) {
  const double c = std::cos(ego.heading()), s = std::sin(ego.heading());
  const Eigen::Vector2d rel = p - Eigen::Vector2d(ego.x(), ego.y());
  return Eigen::Vector2d(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y()) / range;
}

}  // namespace

int frame_size(const ObservationSpec& spec, int karts) {
  if (spec.karts > 0) karts = spec.karts;
  return 8 + 12 * (karts - 1) + 5 * spec.targets + static_cast<int>(spec.ray_angles_deg.size());
}

double cast_ray(const Track& track, const proto::WorldState& state, int ego, const Eigen::Vector2d& origin,
                double heading, double range, double kart_length, double kart_width, bool& hit_kart) {
  const Eigen::Vector2d d(std::cos(heading), std::sin(heading));
  // Walls: sphere tracing. A point at offset q lies at least width/2 - |q|
  // from either wall, so that far along the ray is always safe.
  const double half = track.width() / 2.0;
  double t = 0.0, wall = range;
  double hint = state.karts(ego).s();
  for (int i = 0; i < 64 && t < range; ++i) {
    const TrackPoint tp = track.project(origin + t * d, hint, 25.0);
    hint = tp.s;
    const double clearance = half - std::abs(tp.offset);
    if (clearance < 1e-3) {
      wall = t;
      break;
    }
    t += std::max(clearance, 1e-3);
  }
  double best = std::min(wall, range);
  hit_kart = false;
  for (int j = 0; j < state.karts_size(); ++j) {
    const auto& k = state.karts(j);
    if (j == ego || k.finished() || k.dnf()) continue;
    const double h =
        ray_box(origin, d, Eigen::Vector2d(k.x(), k.y()), k.heading(), kart_length / 2.0, kart_width / 2.0);
    if (h >= 0.0 && h < best) {
      best = h;
      hit_kart = true;
    }
  }
  return best;
}

void observe(const Track& track, const proto::RaceConfig& config, const proto::WorldState& state, int ego,
             const std::vector<Target>& targets, const ObservationSpec& spec, float* out) {
  if (spec.karts > 0 && state.karts_size() > spec.karts)
    throw std::invalid_argument("observation has " + std::to_string(spec.karts) + " kart slots, the race has " +
                                std::to_string(state.karts_size()) + " karts");
  const auto& me = state.karts(ego);
  const double range = spec.range;
  own_values(track, config, me, out);
  out += 8;
  // Teammates first, then opponents, each in config order.
  for (const bool team : {true, false})
    for (int j = 0; j < state.karts_size(); ++j) {
      const auto& k = state.karts(j);
      if (j == ego || (k.team() == me.team()) != team) continue;
      const Eigen::Vector2d p(k.x(), k.y());
      const double distance = (p - Eigen::Vector2d(me.x(), me.y())).norm();
      if (spec.kart_range > 0.0 && distance > spec.kart_range) {  // out of sensing range: as absent
        std::fill(out, out + 12, 0.0f);
        out += 12;
        continue;
      }
      own_values(track, config, k, out);
      const Eigen::Vector2d rel = ego_frame(me, p, range);
      out[8] = static_cast<float>(distance / range);
      out[9] = static_cast<float>(rel.x());
      out[10] = static_cast<float>(rel.y());
      out[11] = static_cast<float>(std::remainder(k.heading() - me.heading(), 2 * std::numbers::pi) / std::numbers::pi);
      out += 12;
    }
  // Fewer karts than slots (a solo race, retired karts are still present):
  // the missing slots read as an absent kart.
  for (int j = state.karts_size(); j < spec.karts; ++j) {
    std::fill(out, out + 12, 0.0f);
    out += 12;
  }
  for (int i = 0; i < spec.targets; ++i) {
    const int c = static_cast<int>(me.checkpoint()) + 1 + i;
    const Target t = i < static_cast<int>(targets.size()) ? targets[static_cast<size_t>(i)]
                                                          : Target{0.0, config.physics().top_speed()};
    const Eigen::Vector2d p = track.point(track.checkpoint(c).s, t.offset);
    const Eigen::Vector2d rel = ego_frame(me, p, range);
    out[0] = static_cast<float>(rel.x());
    out[1] = static_cast<float>(rel.y());
    out[2] = static_cast<float>(rel.norm());
    out[3] = static_cast<float>(t.speed / config.physics().top_speed());
    out[4] = track.is_straight(c) ? 1.0f : 0.0f;
    out += 5;
  }
  const Eigen::Vector2d origin(me.x(), me.y());
  for (double a : spec.ray_angles_deg) {
    bool kart = false;
    const double d = cast_ray(track, state, ego, origin, me.heading() + a * std::numbers::pi / 180.0, range,
                              config.physics().length(), config.physics().width(), kart);
    *out++ = d >= range ? 1.0f : static_cast<float>((kart ? -d : d) / range);
  }
}

void FrameStack::push(const float* frame) {
  const Eigen::Index n = size_;
  const Eigen::Index frames = stacked_.size() / n;
  // Shift older frames back by one slot, newest in front.
  for (Eigen::Index f = frames - 1; f > 0; --f) stacked_.segment(f * n, n) = stacked_.segment((f - 1) * n, n);
  stacked_.head(n) = Eigen::Map<const Eigen::VectorXf>(frame, n);
  if (filled_ == 0)
    for (Eigen::Index f = 1; f < frames; ++f) stacked_.segment(f * n, n) = stacked_.head(n);
  filled_ = std::min(filled_ + 1, static_cast<int>(frames));
}

}  // namespace pitwall
