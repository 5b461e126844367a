#include "server/race_sim.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/config.h"

namespace pitwall::sim {

std::vector<TrackPoint> grid_positions(const Track& track, const proto::RaceConfig& config) {
  const int n = config.karts_size();
  const int rows = (n + 1) / 2;
  const int lanes = track.num_lanes();
  const int left_lane = std::max(0, lanes / 2 - 1);
  const int right_lane = std::min(lanes - 1, left_lane + 1);
  const double spacing = config.rules().grid_row_spacing();
  std::vector<TrackPoint> grid(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int slot = grid_slot(config, i);
    const int row = slot / 2;
    // Pole (slot 0) on the upper lane id, as on a grid the pole is on one side.
    const int lane = (slot % 2 == 0) ? right_lane : left_lane;
    TrackPoint p;
    p.s = track.wrap(static_cast<double>(rows - 1 - row) * spacing);
    p.offset = track.lane_offset(lane);
    p.heading = track.heading(p.s);
    grid[static_cast<size_t>(i)] = p;
  }
  return grid;
}

RaceSim::RaceSim(const Track& track, const proto::RaceConfig& config, const std::vector<double>& initial_wear)
    : track_(track), config_(config), dt_(physics_dt(config)) {
  validate(config_);
  if (!initial_wear.empty() && static_cast<int>(initial_wear.size()) != config_.karts_size())
    throw std::invalid_argument("RaceSim: " + std::to_string(initial_wear.size()) + " initial wears for " +
                                std::to_string(config_.karts_size()) + " karts");
  const double half = track.width() / 2.0;
  world_ = std::make_unique<PhysicsWorld>(
      config_.physics(), std::vector<std::vector<Eigen::Vector2d>>{track.polyline(half), track.polyline(-half)});
  const auto grid = grid_positions(track, config_);
  for (size_t i = 0; i < grid.size(); ++i)
    world_->add_kart(track.point(grid[i].s, grid[i].offset), grid[i].heading,
                     initial_wear.empty() ? config_.physics().initial_wear() : initial_wear[i]);
  referee_ = std::make_unique<Referee>(track_, config_, grid);
  controls_.assign(static_cast<size_t>(num_karts()), Controls{});
  active_.assign(static_cast<size_t>(num_karts()), true);
  obs_.karts.resize(static_cast<size_t>(num_karts()));
  events_.reserve(64);
}

void RaceSim::set_control(int i, const Controls& cmd) {
  controls_.at(static_cast<size_t>(i)) = cmd;
  if (active_[static_cast<size_t>(i)]) world_->set_command(i, cmd);
}

void RaceSim::observe() {
  const int n = num_karts();
  for (int i = 0; i < n; ++i) obs_.karts[static_cast<size_t>(i)] = world_->state(i);
  obs_.gaps.clear();
  // Only pairs whose centres are close enough for a gap below s1 can matter.
  const double reach = config_.physics().length() + config_.rules().s1() + 0.5;
  for (int a = 0; a < n; ++a) {
    if (!active_[static_cast<size_t>(a)]) continue;
    for (int b = a + 1; b < n; ++b) {
      if (!active_[static_cast<size_t>(b)]) continue;
      const double d =
          (obs_.karts[static_cast<size_t>(a)].position - obs_.karts[static_cast<size_t>(b)].position).norm();
      if (d < reach) obs_.gaps.push_back(KartGap{a, b, world_->gap(a, b)});
    }
  }
  obs_.kart_contacts = world_->kart_contacts();
  obs_.wall_contacts = world_->wall_contacts();
}

const std::vector<proto::Event>& RaceSim::step() {
  events_.clear();
  if (over_) return events_;
  world_->step(dt_);
  ++tick_;
  observe();
  referee_->observe(tick_, time(), obs_, events_);
  for (int i = 0; i < num_karts(); ++i) {
    const auto& k = referee_->kart(i);
    if (active_[static_cast<size_t>(i)] && (k.finished || k.dnf)) {
      active_[static_cast<size_t>(i)] = false;
      world_->set_active(i, false);
    }
  }
  if (!referee_->race_over() && time() >= config_.time_limit_s() - 1e-9) referee_->close(tick_, time(), events_);
  over_ = referee_->race_over();
  return events_;
}

void RaceSim::fill_kart(int i, proto::KartState& out) const {
  const auto& kc = config_.karts(i);
  const KartDynamics d = world_->state(i);
  out.set_kart(kc.id());
  out.set_team(kc.team());
  out.set_x(d.position.x());
  out.set_y(d.position.y());
  out.set_heading(d.heading);
  out.set_speed(d.speed);
  out.set_lateral_speed(d.lateral_speed);
  out.set_yaw_rate(d.yaw_rate);
  out.set_wear(d.wear);
  out.set_lateral_limit(d.lateral_limit);
  out.set_throttle(controls_[static_cast<size_t>(i)].throttle);
  out.set_steer(controls_[static_cast<size_t>(i)].steer);
  referee_->fill(i, out);
}

void RaceSim::fill_state(proto::WorldState& out) const {
  out.set_tick(tick_);
  out.set_time(time());
  out.set_phase(over_ ? proto::PHASE_FINISHED : proto::PHASE_RUNNING);
  while (out.karts_size() > num_karts()) out.mutable_karts()->RemoveLast();
  for (int i = 0; i < num_karts(); ++i) {
    proto::KartState* k = i < out.karts_size() ? out.mutable_karts(i) : out.add_karts();
    fill_kart(i, *k);
  }
}

proto::Results RaceSim::results() const {
  proto::Results r = referee_->results();
  r.set_ticks(tick_);
  r.set_race_time(time());
  r.set_completed(over_);
  return r;
}

}  // namespace pitwall::sim
