// One race in memory: Box2D physics + referee + grid, stepped tick by tick.
// The server drives it over DDS; benchmarks and headless training drive it
// directly. No I/O.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/results.pb.h"
#include "proto/world.pb.h"
#include "server/physics.h"
#include "server/referee.h"

namespace pitwall::sim {

// The starting grid: two karts per row in the two middle lanes, rows
// rules.grid_row_spacing apart, grid slot 0 (pole) in the front row. The
// back row sits on checkpoint 0 (the paper's set-up).
std::vector<TrackPoint> grid_positions(const Track& track, const proto::RaceConfig& config);

class RaceSim {
 public:
  // initial_wear, when given, holds one tyre wear per kart (training samples
  // it per kart); otherwise every kart starts at physics.initial_wear.
  RaceSim(const Track& track, const proto::RaceConfig& config, const std::vector<double>& initial_wear = {});

  int num_karts() const { return static_cast<int>(config_.karts_size()); }
  const proto::RaceConfig& config() const { return config_; }
  const Track& track() const { return track_; }

  // Control of kart index i, held until changed; finished karts ignore it.
  void set_control(int i, const Controls& cmd);
  const Controls& control(int i) const { return controls_.at(static_cast<size_t>(i)); }

  // One physics tick: physics, referee, finished karts leave the track, time
  // limit. Returns the events it raised (valid until the next step).
  const std::vector<proto::Event>& step();

  uint64_t tick() const { return tick_; }
  double time() const { return static_cast<double>(tick_) * dt_; }
  bool over() const { return over_; }

  // Full state message of the current tick (events not included).
  void fill_state(proto::WorldState& out) const;
  void fill_kart(int i, proto::KartState& out) const;
  proto::Results results() const;

  const PhysicsWorld& physics() const { return *world_; }
  const Referee& referee() const { return *referee_; }

 private:
  void observe();

  const Track& track_;
  proto::RaceConfig config_;
  double dt_;
  std::unique_ptr<PhysicsWorld> world_;
  std::unique_ptr<Referee> referee_;
  std::vector<Controls> controls_;
  std::vector<bool> active_;
  StepObservation obs_;
  std::vector<proto::Event> events_;
  uint64_t tick_ = 0;
  bool over_ = false;
};

}  // namespace pitwall::sim
