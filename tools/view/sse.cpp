#include "tools/view/sse.h"

namespace pitwall::view {

std::string sse_frame(std::string_view event, std::string_view data, int64_t id) {
  std::string out;
  out.reserve(data.size() + event.size() + 32);
  if (id >= 0) out += "id: " + std::to_string(id) + "\n";
  out += "event: ";
  out += event;
  out += "\n";
  size_t start = 0;
  while (true) {
    const size_t end = data.find('\n', start);
    out += "data: ";
    out += data.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    out += "\n";
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  out += "\n";
  return out;
}

void SseHub::log(std::string_view event, std::string_view data) {
  {
    std::lock_guard lock(mutex_);
    log_.push_back(sse_frame(event, data, static_cast<int64_t>(log_.size())));
  }
  changed_.notify_all();
}

void SseHub::state(std::string_view data) {
  {
    std::lock_guard lock(mutex_);
    state_ = {sse_frame("state", data), ++version_};
  }
  changed_.notify_all();
}

void SseHub::plan(uint32_t kart, std::string_view data) {
  {
    std::lock_guard lock(mutex_);
    plans_[kart] = {sse_frame("plan", data), ++version_};
  }
  changed_.notify_all();
}

bool SseHub::has_news(const SseCursor& c) const {
  if (c.log < log_.size() || c.state < state_.version) return true;
  for (const auto& [kart, p] : plans_) {
    const auto it = c.plans.find(kart);
    if (it == c.plans.end() || it->second < p.version) return true;
  }
  return false;
}

std::string SseHub::next(SseCursor& c, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return closed_ || has_news(c); });
  std::string out;
  if (closed_) return out;
  for (; c.log < log_.size(); ++c.log) out += log_[c.log];
  for (const auto& [kart, p] : plans_) {
    auto& seen = c.plans[kart];
    if (seen < p.version) out += p.frame;
    seen = p.version;
  }
  if (c.state < state_.version) out += state_.frame;
  c.state = state_.version;
  return out;
}

void SseHub::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

bool SseHub::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

size_t SseHub::log_size() const {
  std::lock_guard lock(mutex_);
  return log_.size();
}

}  // namespace pitwall::view
