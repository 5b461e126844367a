// Which karts' agents are alive: the server's view of each agent process.
// An agent is alive while its control writer keeps its DDS liveliness
// (automatic liveliness, lease dds::kLivelinessLease) or, when its writer
// lost it, while its process still runs on this host (a stopped or starved
// process is alive, a killed one is not). An agent on another host whose
// writer lost its liveliness is gone until it regains it. No DDS calls: the
// server passes the writers' participants in; thread-safe (the liveliness
// listener runs on a DDS thread).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/dds.h"

namespace pitwall::sim {

// Whether process `pid` runs on this host (exists and is not a zombie).
bool process_running(uint32_t pid);

class AgentWatch {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  using Running = std::function<bool(uint32_t pid)>;
  AgentWatch(size_t karts, std::string own_host, Running running = process_running);

  // Kart `kart` (index) announced itself from `participant`, process `pid` on `host`.
  void joined(size_t kart, const dds::Guid& participant, const std::string& host, uint32_t pid);
  // A control writer `writer` (of `participant` when known) gained or lost its liveliness.
  void writer(dds_instance_handle_t writer, const std::optional<dds::Guid>& participant, bool alive, time_point now);
  // Every joined kart has a live control writer.
  bool all_writers_live() const;
  // Whose control writer is live now, by kart index.
  std::vector<bool> live_writers() const;
  bool joined(size_t kart) const;
  const dds::Guid& participant(size_t kart) const;
  // Whose agent lives now, by kart index.
  std::vector<bool> alive();

 private:
  struct Agent {
    bool joined = false;
    dds::Guid participant{};
    bool local = false;
    uint32_t pid = 0;
    bool lively = false;   // its control writer holds its liveliness
    time_point lost_at{};  // when it lost it
  };
  std::optional<size_t> kart_of(const dds::Guid& participant) const;

  std::string own_host_;
  Running running_;
  mutable std::mutex mutex_;
  std::vector<Agent> agents_;
  std::map<dds_instance_handle_t, size_t> writers_;  // control writers of the karts' participants only
};

}  // namespace pitwall::sim
