// Stopping a tool that runs races as child processes: SIGINT / SIGTERM set a
// stop flag and end this process's children (each server and agent leads its
// own process group, tools/lib/process.h), so no race outlives the tool.
// Used by pitwall-tournament's local runner and pitwall-generalise.
#pragma once

#include <signal.h>

#include <atomic>
#include <string>
#include <thread>

namespace pitwall {

// A /proc file of a process that may exit while it is read: a failed read
// reads as empty.
std::string read_proc(const std::string& pid, const char* file);

// SIGTERM to every child of this process and its process group.
void end_children();

// While alive: SIGINT and SIGTERM log `on_stop` as a warning, set `stop` and
// end the children (three times, 200 ms apart, for children started while
// it stops); the handlers before it come back when it is destroyed. One at a
// time in a process.
class StopSignals {
 public:
  StopSignals(std::atomic<bool>& stop, std::string on_stop);
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  std::atomic<bool>& stop_;
  std::string on_stop_;
  std::thread thread_;
  struct sigaction old_int_ {
  }, old_term_{};
};

}  // namespace pitwall
