// Referee: turns kart motion into the race: checkpoint passages, laps, lanes
// and lane-change counts, collisions with the kart at fault, illegal lane
// changes, track limits, finishing order, DNFs and team points. Independent of
// Box2D: it sees kart states, contacts and gaps, so scenarios can be built by
// hand in tests.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/event.pb.h"
#include "proto/results.pb.h"
#include "proto/world.pb.h"
#include "server/physics.h"

namespace pitwall::sim {

struct KartGap {
  int a = 0, b = 0;  // kart indices, a < b
  double gap = 0.0;  // closest distance between their bodies, m
};

// What the referee sees after one physics step.
struct StepObservation {
  std::vector<KartDynamics> karts;                 // by kart index (config order)
  std::vector<KartGap> gaps;                       // pairs close enough to matter
  std::vector<std::pair<int, int>> kart_contacts;  // touching pairs, a < b
  std::vector<int> wall_contacts;                  // karts touching a wall
};

// Track-relative race state of one kart.
struct KartRaceState {
  double s = 0.0;                        // arc length on the centre line
  double offset = 0.0;                   // signed lateral offset
  int checkpoint = 0;                    // p: last checkpoint passed
  int passed = 0;                        // checkpoints passed since the start
  int lap = 0;                           // completed laps
  int lane = 0;                          // z at the last checkpoint passed
  int lane_changes = 0;                  // l
  bool on_straight = true;               // y at the last checkpoint passed
  std::vector<double> checkpoint_times;  // last passage time per checkpoint, -1 if none
  bool finished = false;
  bool dnf = false;
  double finish_time = 0.0;
  int position = 0;  // finishing position, 1-based
  int collisions_at_fault = 0;
  int illegal_lane_changes = 0;
  int track_limits = 0;
  double progress = 0.0;  // race progress, metres (lap-aware)
};

class Referee {
 public:
  // `start` gives each kart's starting point in track coordinates (s, offset),
  // by kart index in config order. Karts start having passed the checkpoint
  // at or behind their start point; the finish line is checkpoint 0 after
  // config.laps() laps.
  Referee(const Track& track, const proto::RaceConfig& config, const std::vector<TrackPoint>& start);

  // Called after every physics step; appends the events it raises.
  void observe(uint64_t tick, double time, const StepObservation& obs, std::vector<proto::Event>& events);

  // Ends the race at the time limit: unfinished karts become DNF (events).
  void close(uint64_t tick, double time, std::vector<proto::Event>& events);

  bool race_over() const;  // every kart finished or DNF
  int num_karts() const { return static_cast<int>(karts_.size()); }
  const KartRaceState& kart(int i) const { return karts_.at(static_cast<size_t>(i)); }
  void fill(int i, proto::KartState& out) const;  // track-relative fields of the state message
  proto::Results results() const;                 // finishing order, points, violations

  int lane_change_limit() const { return limit_; }

 private:
  const Track& track_;
  proto::RaceConfig config_;
  int limit_ = 3;
  std::vector<KartRaceState> karts_;
  std::map<std::pair<int, int>, double> last_collision_;  // (at fault, other) -> time
  std::vector<double> last_wall_;
  int finishers_ = 0;
  // Added by the referee implementation (private, no signature changes):
  double last_time_ = 0.0;                         // time of the previous observation (race start: 0)
  std::vector<Eigen::Vector2d> last_pos_;          // last observed position per kart (event x, y)
  std::vector<char> racing_;                       // scratch: racing at the start of observe()
  std::vector<std::pair<double, int>> finishing_;  // scratch: (finish time, kart) in this step

  // Moves kart i to its observed position: checkpoint passages, laps, finish.
  void move_kart(int i, uint64_t tick, double time, const StepObservation& obs, std::vector<proto::Event>& events);
  void judge_pair(uint64_t tick, double time, int a, int b, double gap, const StepObservation& obs,
                  std::vector<proto::Event>& events);
  void charge_collision(uint64_t tick, double time, int at_fault, int other, const StepObservation& obs,
                        std::vector<proto::Event>& events);
  void charge_wall(uint64_t tick, double time, int i, std::vector<proto::Event>& events);
};

// Points for a finishing position (1-based) under the rules; 0 beyond the table.
double points_for_position(const proto::Rules& rules, int position);

}  // namespace pitwall::sim
