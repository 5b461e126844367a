#include "common/scheduling.h"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstring>

namespace pitwall::sched {

bool enter_realtime(int priority, const std::string& who) {
  sched_param param{};
  param.sched_priority = priority;
  if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); err != 0) {
    spdlog::warn(
        "{}: could not run real-time (SCHED_FIFO {}): {}; it needs root, CAP_SYS_NICE or "
        "'ulimit -r {}'. Running at normal priority",
        who, priority, std::strerror(err), priority);
    return false;
  }
  spdlog::info("{}: running real-time (SCHED_FIFO {})", who, priority);
  return true;
}

bool enter_race_priority(const proto::RaceConfig& config, const std::string& who) {
  const int priority = static_cast<int>(config.timing().realtime_priority());
  if (config.mode() != proto::MODE_REALTIME || priority == 0) return false;
  return enter_realtime(priority, who);
}

void leave_realtime() {
  int policy = SCHED_OTHER;
  sched_param param{};
  if (pthread_getschedparam(pthread_self(), &policy, &param) != 0 || policy == SCHED_OTHER) return;
  param.sched_priority = 0;
  if (const int err = pthread_setschedparam(pthread_self(), SCHED_OTHER, &param); err != 0)
    spdlog::warn("could not leave real-time scheduling: {}", std::strerror(err));
}

void yield_to_race(const std::string& who) {
  if (setpriority(PRIO_PROCESS, 0, 19) != 0)
    spdlog::warn("{}: could not lower its priority: {}", who, std::strerror(errno));
  else
    spdlog::debug("{}: running at nice 19 (a spectator yields to the race)", who);
}

}  // namespace pitwall::sched
