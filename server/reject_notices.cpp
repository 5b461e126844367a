#include "server/reject_notices.h"

namespace pitwall::sim {

proto::Event RejectNotices::report(uint32_t key, Key& k) {
  proto::Event e;
  e.set_kind(proto::Event::CONTROL_REJECTED);
  e.set_kart(key);
  e.set_tick(k.tick);
  e.set_time(k.time);
  e.set_count(k.held);
  e.set_detail(k.reason);
  k.held = 0;
  return e;
}

std::optional<proto::Event> RejectNotices::refuse(uint32_t key, const std::string& reason, time_point now,
                                                  uint64_t tick, double time) {
  auto it = keys_.find(key);
  if (it == keys_.end()) {
    if (keys_.size() >= max_keys_) return std::nullopt;
    it = keys_.emplace(key, Key{}).first;
  }
  Key& k = it->second;
  ++k.held;
  k.reason = reason;
  k.tick = tick;
  k.time = time;
  if (k.sent && now - k.last_sent < interval_) return std::nullopt;
  k.sent = true;
  k.last_sent = now;
  return report(key, k);
}

std::vector<proto::Event> RejectNotices::due(time_point now) {
  std::vector<proto::Event> out;
  for (auto& [key, k] : keys_) {
    if (k.held == 0 || now - k.last_sent < interval_) continue;
    k.last_sent = now;
    out.push_back(report(key, k));
  }
  return out;
}

std::vector<proto::Event> RejectNotices::drain() {
  std::vector<proto::Event> out;
  for (auto& [key, k] : keys_)
    if (k.held > 0) out.push_back(report(key, k));
  return out;
}

}  // namespace pitwall::sim
