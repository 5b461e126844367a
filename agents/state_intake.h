// What an agent takes from the state topic before any controller sees it
// (docs/security.md). A state is answered only when it comes from the
// server the agent trusts (the writer that answered its announce: see
// agents/agent.cpp) and keeps the race's bounds: finite numbers, the race's
// karts in config order, checkpoints, lanes, laps and arc lengths in range
// for the track, and a tick that never goes back, never passes the race's
// time limit and never jumps further than the server could have simulated
// since the previous state. Everything else is refused, counted by reason
// and logged (rate-limited); the controller is not called. No DDS: the
// agent says who sent each sample.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/controls.h"
#include "common/log.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/control.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

// Why a state sample was refused.
enum class StateProblem {
  None,
  Untrusted,       // not from the server's writer
  Malformed,       // the payload did not parse
  Karts,           // not the race's karts in config order (count, id, team)
  NonFinite,       // a NaN or infinite number
  OutOfRange,      // a checkpoint, lane, lap, passage count, arc length or time list out of range
  TickBeyondRace,  // a tick past the race's time limit, or a time that is not the tick's
  TickBackwards,   // older than the newest state taken
  TickJump,        // further ahead than the server could have simulated since the previous state
};
constexpr StateProblem kLastStateProblem = StateProblem::TickJump;  // keep it the last value
constexpr int kNumStateProblems = static_cast<int>(kLastStateProblem) + 1;
const char* describe(StateProblem p);

// The bounds a state of one race keeps.
struct StateBounds {
  std::vector<uint32_t> ids, teams;  // the karts, config order
  uint32_t checkpoints = 0, lanes = 0, laps = 0;
  double length = 0.0;    // the track's, metres
  double dt = 0.0;        // physics tick, seconds
  uint64_t max_tick = 0;  // the race's last tick (timing.time_limit_s) and one state more
  uint64_t per_state = 1;
  static StateBounds of(const proto::RaceConfig& config, const Track& track);
};

// The fields of `s` alone (not its tick's order): StateProblem::None when
// it keeps `b`.
StateProblem check_state(const proto::WorldState& s, const StateBounds& b);

// How much faster than real time a lockstep race may run: a tick jump
// beyond this factor times the wall time since the previous state (and
// one state period) is implausible.
constexpr double kMaxSpeedup = 1000.0;

class StateIntake {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  // The controller: the kart's command for a state (ControlLoop::on_state).
  using Drive = std::function<Controls(const proto::WorldState&)>;
  enum class Sender {
    Server,   // the writer of the server the agent trusts
    Unknown,  // no server trusted yet (before the announce was answered)
    Other,    // any other writer
  };
  enum class Step {
    Refused,   // counted (refused()), nothing to do
    Ignored,   // nothing to do (a waiting state listing the kart, a state after its finish)
    Announce,  // a waiting state that does not list the kart yet: announce again
    Finished,  // the server's final state: the race is over
    Repeat,    // the server asks again for an answered tick: send control() again
    Answered,  // the controller answered: send control()
  };

  StateIntake(const proto::RaceConfig& config, const Track& track, int kart_index, Drive drive);

  // One state sample (`parsed`: its payload parsed into `s`) received at `now`.
  Step take(Sender sender, bool parsed, const proto::WorldState& s, time_point now);
  // Whether `s`, from a writer not trusted yet, answers the kart's
  // announce: a valid waiting state listing the kart, or a valid running
  // state (the start, when the waiting state was lost).
  bool answers_announce(const proto::WorldState& s) const;

  const proto::Control& control() const { return control_; }
  bool running() const { return last_tick_ >= 0; }
  uint64_t answered() const { return answered_; }
  uint64_t refused(StateProblem p) const { return refused_[static_cast<size_t>(p)]; }
  uint64_t refused_total() const;
  // "untrusted 3, non-finite 1" (nothing when none was refused).
  std::string refusals_text() const;

 private:
  Step refuse(StateProblem p, const proto::WorldState& s);
  StateProblem check_tick(const proto::WorldState& s, time_point now) const;
  bool listed(const proto::WorldState& s) const;

  StateBounds bounds_;
  int index_;
  uint32_t kart_id_;
  Drive drive_;
  proto::Control control_;
  int64_t last_tick_ = -1;
  time_point last_time_{};
  uint64_t answered_ = 0;
  std::array<uint64_t, kNumStateProblems> refused_{};
  RateLimit log_{10, 1000};
};

}  // namespace pitwall
