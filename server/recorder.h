// The race's record: the replay (header, controls applied, states with their
// events, plans in a timing-independent order, results), the server's log of
// events and progress, the control latency statistics and results.json.
// No DDS, no threads; the caller serialises the calls.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "common/replay.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/results.pb.h"
#include "server/control_desk.h"
#include "server/race_server.h"
#include "server/race_sim.h"

namespace pitwall::sim {

class Recorder {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  // Opens OUT/race.replay and writes its header when options.write_replay.
  Recorder(const proto::RaceConfig& config, const Track& track, const ServerOptions& options);

  // A control applied to a kart.
  void control(const proto::Control& c);
  // After a step: logs its events and the leader every 10 s, records the state.
  void step(const RaceSim& sim, const std::vector<proto::Event>& events);

  // Plans go into the replay in (effective tick, kart) order once their
  // effective tick is at most `upto`, so the replay does not depend on
  // arrival timing. A plan that would come into force after its kart stopped
  // racing (KartSlot.stop_tick) was never in force: dropped.
  void plan(proto::Plan p);
  // Plans held for kart `kart` (id), not yet in the replay.
  size_t pending_plans(uint32_t kart) const;
  void flush_plans(uint64_t upto, const std::vector<KartSlot>& karts);

  // Latency: the state of `tick` was published at `now`; the first control
  // answering it arrived at `now`.
  void published(uint64_t tick, time_point now);
  void answered(uint64_t tick, time_point now);

  // The end: every plan held, the results and the trailer into the replay
  // (deterministic fields only), then wall time and latency statistics into `results`.
  void close(proto::Results& results, double wall_time_s);
  // OUT/results.json with its digest (common/integrity.h), written atomically.
  void write_results_json(const proto::Results& results) const;

 private:
  void log_event(const proto::Event& e) const;
  void progress_log(const RaceSim& sim) const;
  void write_latency(proto::Results& results);

  const proto::RaceConfig& config_;
  ServerOptions options_;
  std::unique_ptr<ReplayWriter> replay_;
  std::map<std::pair<uint64_t, uint32_t>, proto::Plan> pending_plans_;
  std::map<uint64_t, time_point> publish_time_;
  std::vector<float> latency_us_;
};

}  // namespace pitwall::sim
