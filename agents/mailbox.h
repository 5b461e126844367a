// A thread-safe mailbox holding the latest value: the planner thread posts
// plans, the control thread reads the newest without ever waiting on the
// planner's work (the lock guards a pointer swap only).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>

namespace pitwall {

template <class T>
class Mailbox {
 public:
  // Replaces the content; wakes waiters. Returns the new version (1, 2, ...).
  uint64_t post(T value) {
    auto p = std::make_shared<const T>(std::move(value));
    uint64_t v;
    {
      std::lock_guard lock(mutex_);
      latest_ = std::move(p);
      v = ++version_;
    }
    cv_.notify_all();
    return v;
  }

  // The newest value (null before the first post).
  std::shared_ptr<const T> latest() const {
    std::lock_guard lock(mutex_);
    return latest_;
  }

  uint64_t version() const {
    std::lock_guard lock(mutex_);
    return version_;
  }

  // Waits until pred(latest value) holds or the mailbox is closed or the
  // timeout passes; returns the value then (null when never satisfied).
  template <class Pred>
  std::shared_ptr<const T> wait_for(Pred pred, std::chrono::microseconds timeout) const {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return closed_ || (latest_ && pred(*latest_)); });
    return latest_ && pred(*latest_) ? latest_ : nullptr;
  }

  // Waits for a version newer than `seen` (or close); returns it, or null.
  std::shared_ptr<const T> wait_newer(uint64_t seen, std::chrono::microseconds timeout,
                                      uint64_t* version = nullptr) const {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return closed_ || version_ > seen; });
    if (version) *version = version_;
    return version_ > seen ? latest_ : nullptr;
  }

  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  bool closed() const {
    std::lock_guard lock(mutex_);
    return closed_;
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::shared_ptr<const T> latest_;
  uint64_t version_ = 0;
  bool closed_ = false;
};

}  // namespace pitwall
