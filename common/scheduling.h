// How the race's processes share a machine's cores. A live race is a
// real-time loop (state out, controls back, 50 times a second); on a machine
// that also runs a spectator's browser, builds or other races, the normal
// scheduler lets any of those delay it. Timing.realtime_priority puts the
// server and the agents' control path under SCHED_FIFO, ahead of every
// normal process; planners and spectators stay on normal scheduling.
// docs/architecture.md, "Scheduling".
#pragma once

#include <string>

#include "proto/config.pb.h"

namespace pitwall::sched {

// The calling thread under SCHED_FIFO at `priority` (1..99); threads it
// starts afterwards inherit it, so call this before the DDS participant
// exists. False, with a warning naming `who`, when the system refuses (the
// process needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least `priority`).
bool enter_realtime(int priority, const std::string& who);

// A real-time race process's own choice: enter_realtime at the config's
// timing.realtime_priority in a real-time race; nothing in lockstep (a
// lockstep race waits for every control, so no scheduler can delay it into
// a different result) or when the priority is 0. True when it runs real-time.
bool enter_race_priority(const proto::RaceConfig& config, const std::string& who);

// The calling thread back to normal scheduling when it runs real-time, for
// best-effort work beside a real-time loop (an agent's planner: it searches
// for as long as its budget allows and must not hold a core against the
// control path). Threads it starts afterwards inherit normal scheduling.
void leave_realtime();

// A spectator yields to the race: nice 19 for the calling thread and the
// threads it starts afterwards (Linux keeps nice per thread).
void yield_to_race(const std::string& who);

}  // namespace pitwall::sched
