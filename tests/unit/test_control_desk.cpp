// The control desk: which controls the server takes and applies, which it
// refuses and why, and which karts are late or silent, in both modes.
// Expectations worked out by hand in the comments.
#include <doctest/doctest.h>

#include <cmath>
#include <chrono>
#include <limits>
#include <string>

#include "common/config.h"
#include "server/control_desk.h"

using namespace pitwall;
using sim::ControlProblem;

TEST_CASE("control validation: malformed, unknown kart, non-finite, out of range") {
  proto::RaceConfig cfg;
  for (uint32_t id : {3u, 5u}) {
    auto* k = cfg.add_karts();
    k->set_id(id);
    k->set_team(1);
    k->set_controller("x");
  }
  proto::Control c;
  c.set_kart(3);
  c.set_throttle(0.5);
  c.set_steer(-1.0);  // the limit itself is allowed
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::None);
  CHECK(sim::check_control(false, c, 3, cfg) == ControlProblem::Malformed);  // did not parse
  CHECK(sim::check_control(true, c, 5, cfg) == ControlProblem::Malformed);   // key says another kart
  c.set_kart(4);
  CHECK(sim::check_control(true, c, 4, cfg) == ControlProblem::UnknownKart);
  c.set_kart(3);
  c.set_throttle(std::numeric_limits<double>::quiet_NaN());
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::NonFinite);
  c.set_throttle(std::numeric_limits<double>::infinity());
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::NonFinite);
  c.set_throttle(1.0000001);
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::OutOfRange);
  c.set_throttle(0.0);
  c.set_steer(-1.5);
  CHECK(sim::check_control(true, c, 3, cfg) == ControlProblem::OutOfRange);
  CHECK(std::string(sim::describe(ControlProblem::NonFinite)) == "non-finite");
}

// ---- the control desk ------------------------------------------------------
namespace {

using sim::Action;
using sim::ControlDesk;
using sim::Verdict;
using ms = std::chrono::milliseconds;
const ControlDesk::time_point t0{std::chrono::seconds(100)};

// Karts 3 (index 0) and 5 (index 1); timing defaults (stale after 0.25 s).
proto::RaceConfig two_karts(proto::Mode mode) {
  proto::RaceConfig cfg;
  cfg.set_mode(mode);
  for (uint32_t id : {3u, 5u}) {
    auto* k = cfg.add_karts();
    k->set_id(id);
    k->set_team(1);
    k->set_controller("x");
  }
  return cfg;
}

proto::Control control(uint32_t kart, uint64_t tick, double throttle = 0.5, double steer = 0.25) {
  proto::Control c;
  c.set_kart(kart);
  c.set_tick(tick);
  c.set_throttle(throttle);
  c.set_steer(steer);
  return c;
}

Verdict offer(ControlDesk& d, const proto::Control& c, ControlDesk::time_point at = t0) {
  return d.offer(true, c, c.kart(), at, 0).verdict;
}

// The actions as text, e.g. "slow 1, apply 0 (t 10)".
std::string describe(const std::vector<Action>& actions) {
  std::string s;
  for (const auto& a : actions) {
    if (!s.empty()) s += ", ";
    s += a.kind == Action::Apply ? "apply " + std::to_string(a.kart) + " (t " + std::to_string(a.control.tick()) + ")"
                                 : "slow " + std::to_string(a.kart);
  }
  return s;
}

ControlDesk lockstep_desk(const proto::RaceConfig& cfg) {
  ControlDesk d(cfg);
  d.update_racing(0, {true, true});
  return d;
}

}  // namespace

TEST_CASE("lockstep desk: on time, both controls are applied and nobody is late") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.open_tick(10);
  CHECK_FALSE(d.all_arrived());
  CHECK(offer(d, control(5, 10, -0.25)) == Verdict::Taken);
  CHECK_FALSE(d.all_arrived());  // kart 3 still awaited
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);
  CHECK(d.all_arrived());
  const auto actions = d.close_tick();
  CHECK(describe(actions) == "apply 0 (t 10), apply 1 (t 10)");
  CHECK(actions[1].control.throttle() == -0.25);
  CHECK(d.karts()[0].late == 0);
  CHECK(d.karts()[1].late == 0);
  CHECK_FALSE(d.karts()[1].silent);
}

TEST_CASE("lockstep desk: late, silent, back") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  // Late: kart 5 sends nothing for tick 10; at the timeout it falls silent,
  // its slow-down comes first, then kart 3's control.
  d.open_tick(10);
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);
  CHECK_FALSE(d.all_arrived());
  CHECK(describe(d.close_tick()) == "slow 1, apply 0 (t 10)");
  CHECK(d.karts()[1].silent);
  CHECK(d.karts()[1].late == 1);
  // Silent: no longer awaited; slowed every tick; late counted once.
  d.update_racing(12, {true, true});
  d.open_tick(12);
  CHECK_FALSE(d.karts()[1].awaited);
  CHECK(offer(d, control(3, 12)) == Verdict::Taken);
  CHECK(d.all_arrived());  // without kart 5
  CHECK(describe(d.close_tick()) == "apply 0 (t 12), slow 1");
  CHECK(d.karts()[1].late == 1);
  // Back: its control for the open tick is taken and applied; it is awaited
  // again from the next tick, not this one.
  d.open_tick(14);
  CHECK(offer(d, control(5, 14)) == Verdict::Taken);
  CHECK_FALSE(d.karts()[1].silent);
  CHECK_FALSE(d.all_arrived());  // kart 3 awaited
  CHECK(offer(d, control(3, 14)) == Verdict::Taken);
  CHECK(describe(d.close_tick()) == "apply 0 (t 14), apply 1 (t 14)");
  d.open_tick(16);
  CHECK(d.karts()[1].awaited);
  CHECK(offer(d, control(3, 16)) == Verdict::Taken);
  CHECK_FALSE(d.all_arrived());  // kart 5 is awaited again
}

TEST_CASE("lockstep desk: a kart coming back before the timeout is awaited only from the next tick") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.open_tick(10);
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);
  d.close_tick();  // kart 5 silent
  d.open_tick(12);
  CHECK(offer(d, control(3, 12)) == Verdict::Taken);
  CHECK(d.all_arrived());  // closes at once: kart 5 is not waited for
  CHECK(describe(d.close_tick()) == "apply 0 (t 12), slow 1");
}

TEST_CASE("lockstep desk: stale ticks are refused, with the reason") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.open_tick(10);
  const auto early = d.offer(true, control(3, 8), 3, t0, 10);
  CHECK(early.verdict == Verdict::Stale);
  CHECK(early.reason == "stale control for tick 8 (awaiting tick 10)");
  CHECK(offer(d, control(3, 12)) == Verdict::Stale);  // a future tick is not the awaited one either
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);
  CHECK(offer(d, control(5, 10)) == Verdict::Taken);
  d.close_tick();
  CHECK(offer(d, control(5, 10)) == Verdict::Repeat);  // its answer again (the state was published again)
  CHECK(offer(d, control(5, 11)) == Verdict::Stale);   // the tick is closed
  proto::Rejections r;
  d.fill(r);
  CHECK(r.stale() == 3);    // the repeat is not counted
  CHECK(d.refused() == 0);  // stale answers are not bad messages
}

TEST_CASE("control desk: unknown kart, malformed, NaN and out of range are refused and counted") {
  for (auto mode : {proto::MODE_LOCKSTEP, proto::MODE_REALTIME}) {
    CAPTURE(mode);
    const auto cfg = two_karts(mode);
    ControlDesk d(cfg);
    d.update_racing(0, {true, true});
    if (mode == proto::MODE_LOCKSTEP)
      d.open_tick(0);
    else
      d.start(t0);
    const auto unknown = d.offer(true, control(4, 0), 4, t0, 7);
    CHECK(unknown.verdict == Verdict::UnknownKart);
    CHECK(unknown.reason.find("unknown kart control (kart 4") == 0);
    REQUIRE(unknown.notice.has_value());  // to the key it claimed
    CHECK(unknown.notice->kind() == proto::Event::CONTROL_REJECTED);
    CHECK(unknown.notice->kart() == 4);
    CHECK(unknown.notice->tick() == 7);
    CHECK(unknown.notice->detail() == unknown.reason);
    CHECK(d.offer(false, control(3, 0), 3, t0, 7).verdict == Verdict::Malformed);
    CHECK(d.offer(true, control(3, 0), 5, t0, 7).verdict == Verdict::Malformed);  // key of another kart
    const auto nan = d.offer(true, control(3, 0, std::numeric_limits<double>::quiet_NaN()), 3, t0 + ms(1), 7);
    CHECK(nan.verdict == Verdict::NonFinite);
    CHECK_FALSE(nan.notice.has_value());  // key 3 was told 1 ms ago: held back
    CHECK(offer(d, control(3, 0, 0.5, 1.5)) == Verdict::OutOfRange);
    CHECK_FALSE(d.karts()[0].pending.has_value());  // nothing refused is pending
    proto::Rejections r;
    d.fill(r);
    CHECK(r.unknown_kart() == 1);
    CHECK(r.malformed() == 2);
    CHECK(r.non_finite() == 1);
    CHECK(r.out_of_range() == 1);
    CHECK(d.refused() == 5);
    // The held-back refusals of key 3 (the wrong-key one was key 5's) come out at the end.
    uint32_t for_3 = 0;
    for (const auto& e : d.drain_notices())
      if (e.kart() == 3) for_3 += e.count();
    CHECK(for_3 == 2);  // NaN and out of range; the first malformed one was sent at once
  }
}

TEST_CASE("control desk: a kart that is not racing is neither awaited nor controlled") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.update_racing(40, {true, false});  // kart 5 finished
  CHECK(d.karts()[1].stop_tick == 40);
  d.open_tick(40);
  CHECK(offer(d, control(5, 40)) == Verdict::NotRacing);
  CHECK(offer(d, control(3, 40)) == Verdict::Taken);
  CHECK(d.all_arrived());
  CHECK(describe(d.close_tick()) == "apply 0 (t 40)");
  d.end(50);
  CHECK(d.karts()[0].stop_tick == 50);
  CHECK(d.karts()[1].stop_tick == 40);
  proto::Rejections r;
  d.fill(r);
  CHECK(r.stale() == 0);
}

TEST_CASE("real-time desk: on time, late (stale), silent, back, stale tick") {
  const auto cfg = two_karts(proto::MODE_REALTIME);
  ControlDesk d(cfg);
  d.update_racing(0, {true, true});
  d.start(t0);
  // On time: the newest control is applied once.
  const auto first = d.offer(true, control(3, 0), 3, t0 + ms(5), 0);
  CHECK(first.verdict == Verdict::Taken);
  CHECK(first.new_tick);
  CHECK(describe(d.due(t0 + ms(10))) == "apply 0 (t 0)");
  CHECK(describe(d.due(t0 + ms(20))).empty());  // kart 5 not stale yet (0.25 s)
  // Late: 255 ms after kart 3's control and 260 ms after the start, both are stale.
  CHECK(describe(d.due(t0 + ms(260))) == "slow 0, slow 1");
  CHECK(d.karts()[0].late == 1);
  CHECK(d.karts()[1].late == 1);
  // Silent: slowed every tick, counted once.
  CHECK(describe(d.due(t0 + ms(270))) == "slow 0, slow 1");
  CHECK(d.karts()[1].late == 1);
  // Back: kart 5's control is taken and applied at the next tick.
  CHECK(d.offer(true, control(5, 30), 5, t0 + ms(300), 30).verdict == Verdict::Taken);
  CHECK_FALSE(d.karts()[1].silent);
  CHECK(describe(d.due(t0 + ms(310))) == "slow 0, apply 1 (t 30)");
  CHECK(describe(d.due(t0 + ms(320))) == "slow 0");  // kart 5 applied once, fresh for 0.25 s
  // Stale tick: older than its last control.
  const auto old = d.offer(true, control(5, 29), 5, t0 + ms(330), 33);
  CHECK(old.verdict == Verdict::Stale);
  CHECK(old.reason == "stale control for tick 29 (already had tick 30)");
  const auto same = d.offer(true, control(5, 30, 0.1), 5, t0 + ms(330), 33);
  CHECK(same.verdict == Verdict::Taken);  // the same tick again replaces it
  CHECK_FALSE(same.new_tick);
  CHECK(describe(d.due(t0 + ms(340))) == "slow 0, apply 1 (t 30)");
  proto::Rejections r;
  d.fill(r);
  CHECK(r.stale() == 1);
}

TEST_CASE("lockstep desk: a live agent is awaited however late, a gone one is not, back, awaited next tick") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  // Alive and late: the desk never gives up on its own (only the caller's
  // guard closes the tick); the control, however late, is taken.
  d.open_tick(10);
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);
  CHECK_FALSE(d.all_arrived());
  CHECK(offer(d, control(5, 10), t0 + std::chrono::seconds(30)) == Verdict::Taken);
  CHECK(d.all_arrived());
  CHECK(describe(d.close_tick()) == "apply 0 (t 10), apply 1 (t 10)");
  CHECK(d.karts()[1].late == 0);
  // Gone: its agent's process stopped; the tick closes without it, it is
  // slowed down, never awaited, and counted as lost (not late).
  d.update_racing(12, {true, true});
  d.open_tick(12);
  CHECK(offer(d, control(3, 12)) == Verdict::Taken);
  CHECK_FALSE(d.all_arrived());
  d.set_alive(1, false);
  CHECK(d.all_arrived());
  CHECK(describe(d.close_tick()) == "apply 0 (t 12), slow 1");
  CHECK(d.karts()[1].lost == 1);
  CHECK(d.karts()[1].late == 0);
  d.update_racing(14, {true, true});
  d.open_tick(14);
  CHECK_FALSE(d.karts()[1].awaited);
  CHECK(offer(d, control(3, 14)) == Verdict::Taken);
  CHECK(describe(d.close_tick()) == "apply 0 (t 14), slow 1");
  // Back during tick 16: not awaited for this tick (slowed once more), awaited from tick 18.
  d.update_racing(16, {true, true});
  d.open_tick(16);
  d.set_alive(1, true);
  CHECK(offer(d, control(3, 16)) == Verdict::Taken);
  CHECK(d.all_arrived());
  CHECK(describe(d.close_tick()) == "apply 0 (t 16), slow 1");
  d.update_racing(18, {true, true});
  d.open_tick(18);
  CHECK(d.karts()[1].awaited);
  CHECK(offer(d, control(3, 18)) == Verdict::Taken);
  CHECK_FALSE(d.all_arrived());
  CHECK(offer(d, control(5, 18)) == Verdict::Taken);
  CHECK(describe(d.close_tick()) == "apply 0 (t 18), apply 1 (t 18)");
  CHECK(d.karts()[1].lost == 1);  // counted once
}

TEST_CASE("lockstep desk: the guard for a hung live agent makes it late, and it is awaited after its next control") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.open_tick(10);
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);
  CHECK(describe(d.close_tick()) == "slow 1, apply 0 (t 10)");  // the caller's guard ran out
  CHECK(d.karts()[1].late == 1);
  CHECK(d.karts()[1].lost == 0);
  CHECK(d.karts()[1].alive);
}

TEST_CASE("lockstep desk: a gone kart is counted lost once, a control it sent before counts this tick") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.open_tick(10);
  d.set_alive(0, false);
  d.set_alive(0, false);  // no change
  CHECK(d.karts()[0].lost == 1);
  CHECK(offer(d, control(3, 10)) == Verdict::Taken);  // a control from it still counts this tick
  CHECK(offer(d, control(5, 10)) == Verdict::Taken);
  CHECK(describe(d.close_tick()) == "apply 0 (t 10), apply 1 (t 10)");
}

TEST_CASE("real-time desk: controls for future ticks or older than stale_control_s are refused, by reason") {
  const auto cfg = two_karts(proto::MODE_REALTIME);  // 100 Hz physics, stale after 0.25 s: 25 ticks
  ControlDesk d(cfg);
  d.update_racing(0, {true, true});
  d.start(t0);
  const auto future = d.offer(true, control(3, 41), 3, t0, 40);
  CHECK(future.verdict == Verdict::FutureTick);
  CHECK(future.reason == "control for future tick 41 (race at tick 40)");
  // A control claiming the last tick there is does not lock the kart out.
  CHECK(d.offer(true, control(3, INT64_MAX), 3, t0, 40).verdict == Verdict::FutureTick);
  CHECK(d.offer(true, control(3, UINT64_MAX), 3, t0, 40).verdict == Verdict::FutureTick);
  CHECK(d.offer(true, control(3, 40), 3, t0, 40).verdict == Verdict::Taken);
  const auto old = d.offer(true, control(5, 14), 5, t0, 40);
  CHECK(old.verdict == Verdict::TooOld);
  CHECK(old.reason == "control for tick 14 too old (race at tick 40)");
  CHECK(d.offer(true, control(5, 15), 5, t0, 40).verdict == Verdict::Taken);  // 25 ticks old: still taken
  proto::Rejections r;
  d.fill(r);
  CHECK(r.future_tick() == 3);
  CHECK(r.too_old() == 1);
  CHECK(r.stale() == 0);
  CHECK(d.refused() == 4);
}

TEST_CASE("real-time desk: a gone agent's kart is slowed at once, back, its next control counts") {
  const auto cfg = two_karts(proto::MODE_REALTIME);
  ControlDesk d(cfg);
  d.update_racing(0, {true, true});
  d.start(t0);
  CHECK(offer(d, control(5, 0), t0) == Verdict::Taken);
  CHECK(describe(d.due(t0 + ms(10))) == "apply 1 (t 0)");
  d.set_alive(1, false);
  CHECK(describe(d.due(t0 + ms(20))) == "slow 1");  // kart 3 not stale yet; kart 5 gone
  d.set_alive(1, true);
  CHECK(describe(d.due(t0 + ms(30))) == "slow 1");  // back, but no control yet
  CHECK(d.offer(true, control(5, 3), 5, t0 + ms(35), 3).verdict == Verdict::Taken);
  CHECK(describe(d.due(t0 + ms(40))) == "apply 1 (t 3)");
  CHECK(d.karts()[1].late == 0);
  CHECK(d.karts()[1].lost == 1);
}

TEST_CASE("control desk: unknown keys are refused without parsing, their notices are capped") {
  const auto cfg = two_karts(proto::MODE_LOCKSTEP);
  auto d = lockstep_desk(cfg);
  d.open_tick(0);
  CHECK(d.known_key(3));
  CHECK_FALSE(d.known_key(4));
  size_t notices = 0;
  for (uint32_t key = 1000; key < 11000; ++key) notices += d.refuse_unknown_key(key, t0, 0).notice.has_value();
  CHECK(notices == 256);  // one for each of the first 256 keys, none after
  proto::Rejections r;
  d.fill(r);
  CHECK(r.unknown_kart() == 10000);
  CHECK(d.drain_notices().empty());  // nothing held back for the keys beyond the cap
}

TEST_CASE("slow_down_control: brake at half force towards a standstill, wheels straight") {
  auto c = sim::slow_down_control(3, 77, 4.0);
  CHECK(c.kart() == 3);
  CHECK(c.tick() == 77);
  CHECK(c.throttle() == -0.5);
  CHECK(c.steer() == 0.0);
  CHECK(sim::slow_down_control(3, 77, -1.0).throttle() == 0.5);  // rolling backwards: push forwards
  CHECK(sim::slow_down_control(3, 77, 0.15).throttle() == 0.0);  // stopped: never into reverse
  CHECK(sim::slow_down_control(3, 77, -0.15).throttle() == 0.0);
}

// ---- ownership -------------------------------------------------------------

TEST_CASE("ownership: the first claimant owns a kart, later claimants and a second kart are refused, counted") {
  using sim::Claim;
  ControlDesk d(two_karts(proto::MODE_LOCKSTEP));
  CHECK_FALSE(d.owns(3, "agent-a"));  // nobody owns a kart before its announce
  CHECK(d.claim(3, "agent-a") == Claim::Taken);
  CHECK(d.claim(3, "agent-a") == Claim::Again);  // its agent announcing again
  CHECK(d.claim(3, "intruder") == Claim::Owned);
  CHECK(d.claim(5, "agent-a") == Claim::SecondKart);  // one agent process drives one kart
  CHECK_FALSE(d.owner(5).has_value());
  CHECK(d.claim(5, "agent-b") == Claim::Taken);
  CHECK(d.claim(5, "intruder") == Claim::Owned);
  CHECK(d.owns(3, "agent-a"));
  CHECK_FALSE(d.owns(3, "agent-b"));
  CHECK(d.owner(5) == std::optional<std::string>("agent-b"));
  proto::Rejections r;
  d.fill(r);
  CHECK(r.claim_taken() == 2);
  CHECK(r.claim_second_kart() == 1);
  CHECK(d.refused() == 3);
}

TEST_CASE("ownership: one participant may own several external karts (pitwall-view drives them)") {
  auto cfg = two_karts(proto::MODE_REALTIME);
  for (auto& k : *cfg.mutable_karts()) k.set_controller(kHumanController);
  ControlDesk d(cfg);
  CHECK(d.claim(3, "view") == sim::Claim::Taken);
  CHECK(d.claim(5, "view") == sim::Claim::Taken);
}

TEST_CASE("ownership: an assigned owner (a keystore's identity) holds the kart against every announcer") {
  ControlDesk d(two_karts(proto::MODE_LOCKSTEP));
  d.assign_owner(3, "CN=kart-3");
  CHECK(d.claim(3, "first-announcer") == sim::Claim::Owned);
  CHECK(d.claim(3, "CN=kart-3") == sim::Claim::Again);
  CHECK(d.owns(3, "CN=kart-3"));
}

TEST_CASE("ownership: a control from a participant that does not own the kart is refused under its own reason") {
  ControlDesk d(two_karts(proto::MODE_LOCKSTEP));
  d.claim(3, "agent-a");
  d.update_racing(0, {true, true});
  d.open_tick(0);
  const auto offer = d.refuse_not_owner(3, "intruder", t0, 0);
  CHECK(offer.verdict == Verdict::NotOwner);
  REQUIRE(offer.notice.has_value());
  CHECK(offer.notice->kart() == 3);
  CHECK(offer.notice->detail().find("intruder") != std::string::npos);
  CHECK_FALSE(d.karts()[0].pending.has_value());  // nothing taken for kart 3
  proto::Rejections r;
  d.fill(r);
  CHECK(r.not_owner() == 1);
  CHECK(r.stale() + r.malformed() + r.unknown_kart() == 0);
  CHECK(d.refused() == 1);
}
