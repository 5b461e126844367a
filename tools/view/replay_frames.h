// A replay file made into what the page plays: the race description, the
// track as the server publishes it, one state per state period (as the live
// stream has them) and the plans, in the replay's order.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "proto/config.pb.h"
#include "proto/replay.pb.h"
#include "proto/results.pb.h"
#include "proto/track_info.pb.h"
#include "proto/world.pb.h"

namespace pitwall::view {

struct ReplayFrames {
  proto::RaceConfig config;
  proto::TrackInfo track;
  // The state of every state period (and the last one): each carries the
  // events of the ticks since the previous kept state and checkpoint_times
  // rebuilt from the CHECKPOINT events (the replay drops them).
  std::vector<proto::WorldState> states;
  std::vector<proto::Plan> plans;
  std::optional<proto::Results> results;
};

// Builds frames record by record; the header must come first.
class FrameBuilder {
 public:
  void add(const proto::ReplayRecord& record);  // throws std::runtime_error
  ReplayFrames finish();

 private:
  void add_state(const proto::WorldState& state);
  ReplayFrames frames_;
  bool have_header_ = false;
  int per_state_ = 1;
  int checkpoints_ = 0;
  std::vector<std::vector<double>> checkpoint_times_;  // by kart index
  proto::WorldState pending_;  // latest state not kept yet, with the events since the last kept one
  bool has_pending_ = false;
};

// Throws std::runtime_error on an unreadable replay, DamagedFile on a
// truncated or corrupt one unless `accept_damaged` (then warned).
ReplayFrames load_replay_frames(const std::string& path, bool accept_damaged = false);

// {"race": race_json, "track": ..., "states": [...], "plans": [...], "results": ... or null}.
std::string replay_json(const ReplayFrames& frames);

}  // namespace pitwall::view
