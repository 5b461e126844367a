// Server-sent events: the framing of one event and the hub that hands the
// live race to every connected page. The hub keeps the race's log (track,
// config, events, results: a page that joins late or reconnects gets all of
// it), the latest plan of each kart and only the latest state, so a slow
// page skips states and never holds anything up.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace pitwall::view {

// "id: <id>\n" (when id >= 0), "event: <name>\n", one "data: " line per
// line of `data`, then a blank line.
std::string sse_frame(std::string_view event, std::string_view data, int64_t id = -1);

// A page's position in the hub's streams.
struct SseCursor {
  size_t log = 0;                      // log entries already sent
  uint64_t state = 0;                  // version of the state last sent
  std::map<uint32_t, uint64_t> plans;  // kart -> version of its plan last sent
};

class SseHub {
 public:
  // Appends to the log (sent to every page, in order, with id = its index).
  void log(std::string_view event, std::string_view data);
  // Replaces the latest state / the kart's latest plan.
  void state(std::string_view data);
  void plan(uint32_t kart, std::string_view data);
  // Frames the cursor has not seen (log first, then plans, then the
  // state), waiting up to `timeout` for one; empty on timeout or close.
  std::string next(SseCursor& cursor, std::chrono::milliseconds timeout);
  void close();
  bool closed() const;
  size_t log_size() const;
  // Pages connected now: with none, nobody needs the state encoded.
  int watchers() const { return watchers_; }

  // Counts a connected page while it lives.
  class Watch {
   public:
    explicit Watch(SseHub& hub) : hub_(hub) { ++hub_.watchers_; }
    ~Watch() { --hub_.watchers_; }
    Watch(const Watch&) = delete;
    Watch& operator=(const Watch&) = delete;
    SseCursor cursor;

   private:
    SseHub& hub_;
  };

 private:
  struct Versioned {
    std::string frame;
    uint64_t version = 0;
  };
  bool has_news(const SseCursor& c) const;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::string> log_;
  Versioned state_;
  std::map<uint32_t, Versioned> plans_;
  uint64_t version_ = 0;
  bool closed_ = false;
  std::atomic<int> watchers_{0};
};

}  // namespace pitwall::view
