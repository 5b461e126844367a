// The live side of pitwall-view: a DDS participant like any agent, read-only
// on the race (state best-effort keep-last 1, so the server never waits for
// it; plans, results, track, events), feeding the page's hub. With karts to
// drive it also announces them and answers every state with their controls,
// built from the page's input (tools/view/drive.h).
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/dds.h"
#include "common/log.h"
#include "proto/config.pb.h"
#include "proto/control.pb.h"
#include "proto/world.pb.h"
#include "tools/view/drive.h"
#include "tools/view/sse.h"

namespace pitwall::view {

class LiveView {
 public:
  // `drive`: ids of karts of `config` driven from the page (real-time races
  // only; throws std::invalid_argument otherwise).
  LiveView(const proto::RaceConfig& config, std::vector<uint32_t> drive, SseHub& hub);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  // Publishes the locally built track if the server's has not arrived by
  // now; call once, a few seconds after the start.
  void track_fallback();
  // The page's input for a driven kart; false (and `error`) for another kart.
  bool set_input(uint32_t kart, const DriveInput& input, std::string& error);
  bool results_seen() const { return results_seen_; }
  const std::vector<uint32_t>& driven() const { return drive_; }
  uint64_t controls_sent() const { return controls_sent_; }

 private:
  void on_state(dds::Reader& r);
  void drive(const proto::WorldState& state);
  void announce_missing(const proto::WorldState& state);
  void on_events(dds::Reader& r);
  void on_plans(dds::Reader& r);
  void on_results(dds::Reader& r);
  void on_track(dds::Reader& r);
  // Takes every sample of `r`, parsed as a Msg, into use(msg, sample); a
  // sample that does not parse is dropped with a (rate-limited) warning.
  template <class Msg, class Use>
  void take_parsed(dds::Reader& r, const char* what, Use&& use);
  double now_s() const;

  proto::RaceConfig config_;
  std::vector<uint32_t> drive_;
  SseHub& hub_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  dds::Participant participant_;
  std::unique_ptr<dds::Writer> announce_, controls_;
  std::mutex drivers_mutex_;
  std::map<uint32_t, HumanDriver> drivers_;
  std::map<uint32_t, proto::Announce> hello_;
  RateLimit bad_log_;
  proto::WorldState state_;
  std::atomic<bool> track_seen_{false}, results_seen_{false};
  std::atomic<uint64_t> controls_sent_{0};
  int64_t last_tick_ = -1;
  // Readers last: their callbacks use everything above.
  std::vector<std::unique_ptr<dds::Reader>> readers_;
  dds::Reader* events_reader_ = nullptr;
};

}  // namespace pitwall::view
