#include "tools/lib/stop_signals.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace pitwall {
namespace {

// The signal handler writes the signal number through a pipe to the watcher
// thread (a handler may do little else); 0 ends the watcher.
int g_signal_pipe[2] = {-1, -1};
extern "C" void on_stop_signal(int sig) {
  const unsigned char c = static_cast<unsigned char>(sig);
  const ssize_t n = ::write(g_signal_pipe[1], &c, 1);
  (void)n;
}

}  // namespace

std::string read_proc(const std::string& pid, const char* file) {
  // ::read, not a stream: libstdc++'s streams turn ESRCH into an exception.
  std::string out;
  const int fd = ::open(("/proc/" + pid + "/" + file).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      out.clear();
      break;
    }
    out.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

void end_children() {
  const pid_t me = ::getpid();
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string pid = entry.path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = read_proc(pid, "stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    char state = 0;
    long ppid = 0;
    if (std::sscanf(stat.c_str() + close + 1, " %c %ld", &state, &ppid) != 2 || ppid != me) continue;
    const pid_t p = static_cast<pid_t>(std::stol(pid));
    ::kill(-p, SIGTERM);  // children lead their own process groups
    ::kill(p, SIGTERM);
  }
}

StopSignals::StopSignals(std::atomic<bool>& stop, std::string on_stop) : stop_(stop), on_stop_(std::move(on_stop)) {
  if (::pipe2(g_signal_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, &old_int_);
  ::sigaction(SIGTERM, &sa, &old_term_);
  thread_ = std::thread([this] {
    unsigned char c = 0;
    while (::read(g_signal_pipe[0], &c, 1) == 1) {
      if (c == 0) return;
      spdlog::warn("signal {}: stopping; {}", static_cast<int>(c), on_stop_);
      stop_ = true;
      for (int i = 0; i < 3; ++i) {
        end_children();
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    }
  });
}

StopSignals::~StopSignals() {
  ::sigaction(SIGINT, &old_int_, nullptr);
  ::sigaction(SIGTERM, &old_term_, nullptr);
  const unsigned char zero = 0;
  const ssize_t n = ::write(g_signal_pipe[1], &zero, 1);
  (void)n;
  thread_.join();
  ::close(g_signal_pipe[0]);
  ::close(g_signal_pipe[1]);
  g_signal_pipe[0] = g_signal_pipe[1] = -1;
}

}  // namespace pitwall
