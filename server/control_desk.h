// The control desk: decides which controls the server takes, which it
// refuses and why, which karts are awaited, late, silent or gone, and what
// to apply to each kart on a tick, in both modes. No DDS, no threads, no
// clock of its own: the caller passes the time and serialises the calls.
//
// Liveness. The caller says when a kart's agent is gone (its process
// stopped running: set_alive(false)) and when it is back (set_alive(true)).
// A kart whose agent is gone is slowed down (slow_down_control) and never
// awaited; lockstep awaits it again from the tick after it came back.
// Lockstep. open_tick(t) awaits one control for tick t from every racing
// kart whose agent is alive and that is not silent; offer() takes a control
// only for the awaited tick while the tick is open. The caller waits for
// every awaited control as long as its agent lives; close_tick() closes the
// tick when all arrived, or at the guard for hung but live agents
// (timing.control_timeout_s): every awaited kart without a control then
// falls silent (one late control, KartSlot.late) and is awaited again from
// the tick after its next control.
// Ownership. A kart belongs to one principal (who sent a message, as the
// transport knows it): the first that claimed it (claim(), from its
// announce), or the one the caller assigned (assign_owner()). The caller
// asks owns() before it offers a control and refuses the others'
// (refuse_not_owner()); plans and announces likewise (docs/security.md).
// Real time. offer() takes a control for a tick the race has reached, not
// older than the kart's last one nor older than stale_control_s of race
// time; due(now) per physics tick applies each kart's newest control once,
// and makes silent a kart whose last control is older than stale_control_s.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/controls.h"
#include "common/log.h"
#include "proto/config.pb.h"
#include "proto/control.pb.h"
#include "proto/event.pb.h"
#include "proto/results.pb.h"
#include "server/reject_notices.h"

namespace pitwall::sim {

// Who sent a message. In an open race the server names a sender by its DDS
// participant (its GUID in hex: server/race_server.cpp, principal_of); with
// a keystore it can name the identity the participant authenticated with
// (docs/security.md). The desk only compares them.
using Principal = std::string;

// An announce claiming a kart.
enum class Claim {
  Taken,       // the kart had no owner: the claimant owns it now
  Again,       // the claimant owns it already (its agent announcing again)
  Owned,       // another principal owns it: refused (Rejections.claim_taken)
  SecondKart,  // the claimant owns another kart, and neither is external (an agent process drives one kart;
               // pitwall-view drives several external ones): refused (Rejections.claim_second_kart)
};

enum class ControlProblem {
  None,
  Malformed,    // the payload did not parse, or its kart differs from the envelope's key
  UnknownKart,  // no such kart in the race
  NonFinite,    // NaN or infinite throttle or steer
  OutOfRange,   // throttle or steer outside [-1, 1]; the last value (describe names 0..OutOfRange)
};

const char* describe(ControlProblem p);

// `parsed` says whether the payload parsed into `c`; `key` is the envelope's kart.
ControlProblem check_control(bool parsed, const proto::Control& c, uint32_t key, const proto::RaceConfig& config);

// The control of a silent kart moving at `speed`: brake at half force
// towards a standstill (never into reverse), wheels straight.
proto::Control slow_down_control(uint32_t kart, uint64_t tick, double speed);

// What the desk keeps per kart (index in config order).
struct KartSlot {
  uint32_t id = 0;
  std::optional<proto::Control> pending;  // taken, not yet applied
  std::chrono::steady_clock::time_point last_control_time{};
  int64_t last_control_tick = -1;   // tick of the newest control taken
  uint64_t late = 0;                // times it fell silent (Results.late_controls)
  bool racing = false;              // neither finished nor DNF
  bool awaited = false;             // lockstep: a control is awaited this tick
  bool silent = false;              // its controls stopped coming, or its agent is gone
  bool alive = true;                // its agent's process runs (set_alive)
  uint64_t lost = 0;                // times its agent was found gone (Results.agent_lost)
  uint64_t stop_tick = UINT64_MAX;  // tick at which it stopped racing
  std::optional<Principal> owner;   // who may drive it (claim, assign_owner)
  bool external = false;            // driven from outside the launcher (common/config.h, is_external)
};

// Repeat: lockstep, the control again for a tick the kart already answered
// (the server published the state again while it waited): ignored, not
// counted, so that the replay does not depend on when the wait republished.
enum class Verdict {
  Taken,
  NotRacing,
  Malformed,
  UnknownKart,
  NonFinite,
  OutOfRange,
  Stale,
  FutureTick,
  TooOld,
  Repeat,
  NotOwner
};

struct Offer {
  Verdict verdict = Verdict::Taken;
  std::string reason;                  // why it was refused (empty when taken or not racing)
  bool new_tick = false;               // taken, and for a newer tick than the kart's previous control
  std::optional<proto::Event> notice;  // CONTROL_REJECTED to send now (rate-limited per key)
};

// One thing to do to a kart this tick.
struct Action {
  enum Kind { Apply, SlowDown };
  Kind kind = Apply;
  size_t kart = 0;         // index
  proto::Control control;  // Apply: the control taken
};

class ControlDesk {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  explicit ControlDesk(const proto::RaceConfig& config);

  // A control sample (`parsed`: the payload parsed into c; `key`: its
  // envelope's kart) at `now`, while the race is at tick `race_tick`.
  Offer offer(bool parsed, const proto::Control& c, uint32_t key, time_point now, uint64_t race_tick);
  // Whether `key` is a kart of the race (a sample on another key is refused
  // by refuse_unknown_key without parsing it: a flood of random keys costs
  // a count, and a notice for at most RejectNotices' key cap).
  bool known_key(uint32_t key) const;
  Offer refuse_unknown_key(uint32_t key, time_point now, uint64_t race_tick);
  // An announce for kart `key` (a kart of the race: known_key) from `from`.
  // The first claimant owns the kart for the whole race; a later claimant
  // is refused and counted (the caller logs it and raises CLAIM_REFUSED),
  // and so is a claimant that owns another kart unless both are external.
  Claim claim(uint32_t key, const Principal& from);
  // Kart `key` belongs to `who` from now on, whoever announces (with a
  // keystore: the identity the permissions give kart `key`).
  void assign_owner(uint32_t key, Principal who);
  // Whether `from` owns kart `key` (nobody owns a kart that has no owner yet).
  bool owns(uint32_t key, const Principal& from) const;
  const std::optional<Principal>& owner(uint32_t key) const;
  // A control for kart `key` from `from`, which does not own it (owns()
  // said no): refused, counted (Rejections.not_owner), the key told.
  Offer refuse_not_owner(uint32_t key, const Principal& from, time_point now, uint64_t race_tick);
  // Held-back CONTROL_REJECTED notices now due; drain: all of them (the end).
  std::vector<proto::Event> due_notices(time_point now) { return notices_.due(now); }
  std::vector<proto::Event> drain_notices() { return notices_.drain(); }

  // Which karts race, at `tick` (after each step; before the first tick).
  void update_racing(uint64_t tick, const std::vector<bool>& racing);
  // Kart `kart` (index): its agent is alive (again), or gone.
  void set_alive(size_t kart, bool alive);
  // Lockstep: await tick `tick` from every racing kart that is not silent
  // and whose agent is alive.
  void open_tick(uint64_t tick);
  bool all_arrived() const;
  // Lockstep: the tick's controls are in, or the guard passed: every
  // awaited kart without one falls silent. What to apply, in order: the
  // slow-downs of the karts that fell silent now, then by kart the controls
  // taken and the slow-downs of karts silent before. The tick is closed.
  std::vector<Action> close_tick();
  // The race ended at `tick`: karts still racing stopped there.
  void end(uint64_t tick);
  // Real time: the race starts at `now` (every kart's controls count as fresh).
  void start(time_point now);
  // Real time, once per physics tick: what to apply.
  std::vector<Action> due(time_point now);

  const std::vector<KartSlot>& karts() const { return slots_; }
  uint64_t awaited_tick() const { return awaited_tick_; }
  // Control and claim rejections so far (their fields of Results.rejected).
  void fill(proto::Rejections& out) const;
  uint64_t refused() const;

 private:
  Offer refuse(Verdict v, std::string reason, uint32_t key, time_point now, uint64_t race_tick);
  bool stale_tick(const KartSlot& k, uint64_t tick) const;
  std::optional<Offer> refuse_tick(const KartSlot& k, const proto::Control& c, uint32_t key, time_point now,
                                   uint64_t race_tick);
  void take(KartSlot& k, const proto::Control& c, time_point now, Offer& offer);
  void fall_silent(KartSlot& k, const char* why);

  proto::RaceConfig config_;
  bool lockstep_;
  double dt_;
  std::chrono::duration<double> stale_after_;
  uint64_t max_age_ticks_;  // real time: a control older than this (stale_control_s) is refused
  std::vector<KartSlot> slots_;
  uint64_t awaited_tick_ = 0;
  bool accepting_ = false;  // controls are taken now
  KartSlot* slot_of(uint32_t key);
  const KartSlot* slot_of(uint32_t key) const;

  std::map<Verdict, uint64_t> refusals_;  // controls refused, by verdict
  uint64_t claim_taken_ = 0, claim_second_kart_ = 0;
  RejectNotices notices_;
  RateLimit bad_log_{10, 10000}, late_log_;  // a flood logs a line per 10,000
};

}  // namespace pitwall::sim
