// CONTROL_REJECTED events for the events topic: the client whose control was
// refused learns why. At most one event per key per `interval`, so a flood
// of bad controls costs bounded bandwidth; an event stands for every
// rejection of its key since the previous one (Event.count), and detail names
// the latest reason. At most `max_keys` keys are told (the first ones
// refused): a flood of random keys costs no memory beyond them (its
// rejections are counted by the desk). No DDS, no clock: time is passed in.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "proto/event.pb.h"

namespace pitwall::sim {

class RejectNotices {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  static constexpr size_t kMaxKeys = 256;  // keys that get notices; the others are counted only
  explicit RejectNotices(std::chrono::milliseconds interval = std::chrono::milliseconds(100),
                         size_t max_keys = kMaxKeys)
      : interval_(interval), max_keys_(max_keys) {}

  // A control claiming kart `key` was refused for `reason` at `now` (race
  // tick and time for the event). Returns the event to send now, if any.
  std::optional<proto::Event> refuse(uint32_t key, const std::string& reason, time_point now, uint64_t tick,
                                     double time);
  // Events for keys whose held-back rejections are due (interval elapsed).
  std::vector<proto::Event> due(time_point now);
  // Every held-back rejection, due or not (the race ends).
  std::vector<proto::Event> drain();

 private:
  struct Key {
    time_point last_sent{};
    bool sent = false;
    uint32_t held = 0;  // rejections not yet reported
    std::string reason;
    uint64_t tick = 0;
    double time = 0.0;
  };
  static proto::Event report(uint32_t key, Key& k);

  std::chrono::milliseconds interval_;
  size_t max_keys_;
  std::map<uint32_t, Key> keys_;
};

}  // namespace pitwall::sim
