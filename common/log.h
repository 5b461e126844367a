// Logging set-up shared by every process: spdlog to stderr with the process
// role in each line, level from the command line ("trace".."off").
#pragma once

#include <string>

namespace pitwall {

void init_logging(const std::string& role, const std::string& level = "info");

// Logs the first `first` occurrences, then one in every `every`: for bad
// input that may arrive at the message rate.
class RateLimit {
 public:
  RateLimit(unsigned first = 10, unsigned every = 100) : first_(first), every_(every) {}
  bool allow() {
    ++count_;
    return count_ <= first_ || count_ % every_ == 0;
  }
  unsigned long count() const { return count_; }

 private:
  unsigned first_, every_;
  unsigned long count_ = 0;
};

}  // namespace pitwall
