// The ego's section times as its own low level drives them: the part of a
// hierarchical agent's time model that the paper's equations leave out
// (docs/mcts.md, "Calibration against the server's physics").
//
// After each plan the planner hands over the plan's predicted passage times;
// at each state it plans from, the passages since the last one are scored.
// A section from passage q - 1 to q whose both ends a plan predicted gives a
// sample: the time achieved minus the equations' time (the plan's section
// time less the correction the plan carried there), clipped to half the
// equations' time. The correction of that track section moves towards the
// sample at `rate` (1: the last sample; 0.5: an average of the recent
// laps). What it learns depends only on the states and the plans, so a
// lockstep race stays deterministic.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace pitwall::racing {

class SectionTimes {
 public:
  // `checkpoints`: the track's; `rate` in (0, 1].
  SectionTimes(int checkpoints, double rate);

  // The kart's passages since the last call, scored against their predictions.
  void observe(const proto::KartState& me);
  // The plan just made from a state of this kart (observed first).
  void planned(const proto::Plan& plan);
  // Per track checkpoint k: seconds to add to the equations' time of section k.
  const std::vector<double>& correction() const { return correction_; }

 private:
  struct Prediction {
    uint32_t from = 0, to = 0;  // the track checkpoints of passages q - 1 and q
    double section_s = 0.0;     // the plan's time from passage q - 1 to q
    double applied_s = 0.0;     // the correction it carried there
  };
  void score(const proto::KartState& me, const Prediction& p);

  double rate_;
  std::vector<double> correction_;
  std::map<uint32_t, Prediction> predicted_;  // by the passage q that ends the section
};

}  // namespace pitwall::racing
