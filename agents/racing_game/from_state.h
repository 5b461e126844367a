// The racing game of a race in progress: the adapter from the wire format
// (proto::WorldState, proto::RaceConfig) to the pure game (game.h).
#pragma once

#include <vector>

#include "agents/racing_game/game.h"
#include "common/raceline.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/world.pb.h"

namespace pitwall::racing {

// Builds the game of kart `ego` (index into state.karts and config.karts):
// the ego is player 0; the others within params.others_checkpoints (and
// others_radius_m when set), neither finished nor out, follow in kart order
// (at most kMaxPlayers, the nearest kept). Starting states from the
// WorldState: lane, lane changes, wear, speed (the band holding it, its
// measured value below the lowest band), and time = the kart's passage time
// of its last checkpoint minus the ego's (checkpoint_times), which for a
// kart at the ego's checkpoint is the paper's time difference at the last
// checkpoint both passed. The final checkpoint is the ego's + horizon, or
// the finish line if that comes first. The lane-change limit is the race's
// (common/rules.h) less params.lane_change_reserve.
//
// With a racing line, the lateral choices are the lanes and the line (choice
// index = the number of lanes): its offset, referee lane (Track::lane_at) at
// each checkpoint, length and tightest radius per section come from the line.
// `start` holds what the plan in force commits the ego to before this plan
// takes over: its choice at its last checkpoint (-1: the measured lane) and,
// per step from it, the choice of the ego's move there (-1: free); and, per
// track checkpoint k, the correction of the ego's time of section k
// (Section::ego_correction_s; empty: none).
struct EgoStart {
  int choice = -1;
  std::vector<int> forced;
  std::vector<double> correction_s;
};
RacingGame make_game(const proto::WorldState& state, const Track& track, const proto::RaceConfig& config, int ego,
                     const GameParams& params = {}, const RacingLine* line = nullptr, const EgoStart& start = {});

}  // namespace pitwall::racing
