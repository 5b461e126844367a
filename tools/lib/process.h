// Child processes for the launchers: spawned with posix_spawn, output to a
// log file, killed (process group) when the handle goes away unfinished.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace pitwall {

struct ExitStatus {
  int code = -1;   // exit code, or -1 when killed by a signal
  int signal = 0;  // the signal, when killed
  bool ok() const { return code == 0; }
  std::string describe() const;
};

class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path);  // throws
  ~ChildProcess();
  ChildProcess(ChildProcess&&) noexcept;
  ChildProcess& operator=(ChildProcess&&) = delete;
  ChildProcess(const ChildProcess&) = delete;

  std::optional<ExitStatus> poll();  // non-blocking
  ExitStatus wait();
  void terminate();      // SIGTERM, then SIGKILL after a grace period
  void signal(int sig);  // to the child's process group
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_path_; }

 private:
  pid_t pid_ = -1;
  std::optional<ExitStatus> status_;
  std::string log_path_;
};

// The folder of the running executable (to find sibling binaries), as it
// was at the first call (call it once early in main).
std::string executable_dir();
// Last `lines` lines of a text file.
std::string tail_file(const std::string& path, int lines);

}  // namespace pitwall
