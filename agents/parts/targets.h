// Target sources: where a kart should be at each coming checkpoint (a lateral
// offset and a speed), the "next k waypoints" a policy observes and the
// training rewards score. One part for the three kinds the paper's MARL
// controllers use, raced by the RL trackers and trained by the training
// environment alike:
//   plan         the plan in force (read with the plan reader): the planned
//                lane and speed at each coming checkpoint (mcts-rl); without
//                a waypoint for a checkpoint the previous target is held (at
//                first: the kart's own lane at the racing line's speed);
//   racing line  the racing line's offset and speed at each checkpoint (fixed-rl);
//   checkpoints  the checkpoint centres at top speed (e2e: the track ahead only).
// With min_lane_radius > 0 (plan and racing line) the targets are made
// drivable (make_drivable below).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/raceline.h"
#include "common/track.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

// Where the kart should be at an upcoming checkpoint: lateral offset and speed.
struct Target {
  double offset = 0.0;
  double speed = 0.0;
};

enum class TargetKind { Plan, RacingLine, Checkpoints };  // Checkpoints last (target_kind_name)
std::string target_kind_name(TargetKind kind);

class TargetSource {
 public:
  // `line` (plan and racing line) must outlive the source.
  TargetSource(TargetKind kind, const Track& track, const RacingLine* line, double top_speed,
               double min_lane_radius = 0.0);

  TargetKind kind() const { return kind_; }
  // The targets of the `count` checkpoints after the kart's last one.
  std::vector<Target> ahead(const proto::KartState& me, const proto::Plan* plan, int count) const;
  // The target of the kart's `passed`-th passage, at checkpoint `checkpoint`
  // (a plan without that waypoint: the centre line at top speed).
  Target at_passage(const proto::Plan* plan, uint32_t passed, int checkpoint) const;

 private:
  TargetKind kind_;
  const Track& track_;
  const RacingLine* line_;
  double top_speed_;
  double min_lane_radius_;
};

// The tightest radius of the lane at `offset` over the sections before and
// after checkpoint c (0 when both are straight).
double tightest_radius(const Track& track, int c, double offset);

// Targets made drivable: a target in a corner whose lane would turn tighter
// than `min_radius` (the sections before and after its checkpoint) moves out
// to the nearest lane that does not, or the outermost; its speed is capped at
// the grip limit sqrt(a_lat r) of the lane it ends on. mcts-rl uses 12 m
// (docs/training.md says how it was chosen).
void make_drivable(const Track& track, const proto::KartState& me, double a_lat, double min_radius,
                   std::vector<Target>& targets);

}  // namespace pitwall
