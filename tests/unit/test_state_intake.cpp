// The agent's state intake: only the trusted server's states that keep the
// race's bounds reach the controller; each bad field is refused, counted
// under its reason, and the controller is not called.
#include <doctest/doctest.h>

#include <chrono>
#include <limits>

#include "agents/state_intake.h"
#include "common/config.h"
#include "common/track.h"
#include "server/race_sim.h"

using namespace pitwall;
using Sender = StateIntake::Sender;
using Step = StateIntake::Step;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const StateIntake::time_point t0{std::chrono::seconds(1000)};

proto::RaceConfig two_karts() {
  proto::RaceConfig c;
  c.set_track(std::string(PITWALL_SOURCE_DIR) + "/tracks/oval.track");
  c.set_laps(2);
  for (uint32_t id : {1u, 2u}) {
    auto* k = c.add_karts();
    k->set_id(id);
    k->set_team(id);
    k->set_controller("lane-follower");
  }
  return c;
}

// The intake of kart 1 with a controller that counts its calls, and a real
// state of the race (the server's RaceSim) to spoil field by field.
struct Fixture {
  proto::RaceConfig config = two_karts();
  Track track = Track::load(config.track());
  int calls = 0;
  StateIntake intake{config, track, 0, [this](const proto::WorldState&) {
                       ++calls;
                       return Controls{0.5, 0.1};
                     }};
  proto::WorldState state() const {
    sim::RaceSim sim(track, config);
    proto::WorldState w;
    sim.fill_state(w);
    return w;
  }
  proto::WorldState at(uint64_t tick) const {
    auto w = state();
    w.set_tick(tick);
    w.set_time(static_cast<double>(tick) * physics_dt(config));
    return w;
  }
};

}  // namespace

TEST_CASE("a valid state from the server is answered once, asked again, the same control is sent again") {
  Fixture f;
  CHECK(f.intake.take(Sender::Server, true, f.state(), t0) == Step::Answered);
  CHECK(f.calls == 1);
  CHECK(f.intake.control().kart() == 1);
  CHECK(f.intake.control().throttle() == 0.5);
  CHECK(f.intake.take(Sender::Server, true, f.state(), t0) == Step::Repeat);
  CHECK(f.calls == 1);
  CHECK(f.intake.take(Sender::Server, true, f.at(2), t0 + std::chrono::milliseconds(1)) == Step::Answered);
  CHECK(f.calls == 2);
  CHECK(f.intake.refused_total() == 0);
}

TEST_CASE("each bad field is refused under its reason and the controller is not called") {
  struct Case {
    const char* name;
    void (*spoil)(proto::WorldState&);
    StateProblem why;
  };
  const Case cases[] = {
      {"NaN speed", [](proto::WorldState& w) { w.mutable_karts(0)->set_speed(kNaN); }, StateProblem::NonFinite},
      {"infinite x", [](proto::WorldState& w) { w.mutable_karts(1)->set_x(kInf); }, StateProblem::NonFinite},
      {"NaN arc length", [](proto::WorldState& w) { w.mutable_karts(0)->set_s(kNaN); }, StateProblem::NonFinite},
      {"NaN checkpoint time", [](proto::WorldState& w) { w.mutable_karts(0)->set_checkpoint_times(0, kNaN); },
       StateProblem::NonFinite},
      {"NaN time", [](proto::WorldState& w) { w.set_time(kNaN); }, StateProblem::NonFinite},
      {"huge lane", [](proto::WorldState& w) { w.mutable_karts(1)->set_lane(4000000000u); }, StateProblem::OutOfRange},
      {"lane one past the last", [](proto::WorldState& w) { w.mutable_karts(0)->set_lane(4); },
       StateProblem::OutOfRange},
      {"checkpoint out of range", [](proto::WorldState& w) { w.mutable_karts(0)->set_checkpoint(1000); },
       StateProblem::OutOfRange},
      {"lap beyond the race", [](proto::WorldState& w) { w.mutable_karts(0)->set_lap(3); }, StateProblem::OutOfRange},
      {"arc length past the track", [](proto::WorldState& w) { w.mutable_karts(0)->set_s(1e9); },
       StateProblem::OutOfRange},
      {"checkpoint times of another track", [](proto::WorldState& w) { w.mutable_karts(0)->add_checkpoint_times(1); },
       StateProblem::OutOfRange},
      {"kart out of range (a kart too many)", [](proto::WorldState& w) { *w.add_karts() = w.karts(0); },
       StateProblem::Karts},
      {"a kart missing", [](proto::WorldState& w) { w.mutable_karts()->RemoveLast(); }, StateProblem::Karts},
      {"another kart's id", [](proto::WorldState& w) { w.mutable_karts(1)->set_kart(7); }, StateProblem::Karts},
      {"huge tick",
       [](proto::WorldState& w) {
         w.set_tick(uint64_t{1} << 60);
         w.set_time(static_cast<double>(w.tick()) * 0.01);
       },
       StateProblem::TickBeyondRace},
      {"a time that is not the tick's", [](proto::WorldState& w) { w.set_time(50.0); }, StateProblem::TickBeyondRace},
      {"finished with a huge tick",
       [](proto::WorldState& w) {
         w.set_phase(proto::PHASE_FINISHED);
         w.set_tick(uint64_t{1} << 40);
         w.set_time(static_cast<double>(w.tick()) * 0.01);
       },
       StateProblem::TickBeyondRace},
  };
  for (const auto& c : cases) {
    CAPTURE(c.name);
    Fixture f;
    auto w = f.state();
    c.spoil(w);
    CHECK(check_state(w, StateBounds::of(f.config, f.track)) == c.why);
    CHECK(f.intake.take(Sender::Server, true, w, t0) == Step::Refused);
    CHECK(f.calls == 0);
    CHECK(f.intake.refused(c.why) == 1);
    CHECK(f.intake.refused_total() == 1);
    CHECK_FALSE(f.intake.running());
    // The next good state is answered: a refusal leaves no trace.
    CHECK(f.intake.take(Sender::Server, true, f.state(), t0) == Step::Answered);
    CHECK(f.calls == 1);
  }
}

TEST_CASE("ticks: backwards and implausible jumps are refused, a jump the wall clock allows is not") {
  Fixture f;
  CHECK(f.intake.take(Sender::Server, true, f.at(100), t0) == Step::Answered);
  CHECK(f.intake.take(Sender::Server, true, f.at(98), t0 + std::chrono::milliseconds(1)) == Step::Refused);
  CHECK(f.intake.refused(StateProblem::TickBackwards) == 1);
  // 1 ms after tick 100: at most 2 + 0.001 s / 0.01 s * 1000 = 102 ticks ahead.
  CHECK(f.intake.take(Sender::Server, true, f.at(300), t0 + std::chrono::milliseconds(1)) == Step::Refused);
  CHECK(f.intake.refused(StateProblem::TickJump) == 1);
  CHECK(f.calls == 1);
  // The same tick a second later (a stopped agent resumed) is plausible.
  CHECK(f.intake.take(Sender::Server, true, f.at(300), t0 + std::chrono::seconds(1)) == Step::Answered);
  CHECK(f.calls == 2);
  // A final state from the server jumping far ahead within a millisecond is refused too.
  auto fin = f.at(9000);
  fin.set_phase(proto::PHASE_FINISHED);
  CHECK(f.intake.take(Sender::Server, true, fin, t0 + std::chrono::milliseconds(1001)) == Step::Refused);
  CHECK(f.intake.refused(StateProblem::TickJump) == 2);
  fin = f.at(302);
  fin.set_phase(proto::PHASE_FINISHED);
  CHECK(f.intake.take(Sender::Server, true, fin, t0 + std::chrono::milliseconds(1002)) == Step::Finished);
  CHECK(f.calls == 2);
}

TEST_CASE("only the trusted server's states count: others are refused, even a final state") {
  Fixture f;
  auto fin = f.state();
  fin.set_phase(proto::PHASE_FINISHED);
  CHECK(f.intake.take(Sender::Other, true, fin, t0) == Step::Refused);
  CHECK(f.intake.take(Sender::Other, true, f.state(), t0) == Step::Refused);
  CHECK(f.intake.take(Sender::Unknown, true, f.state(), t0) == Step::Refused);
  CHECK(f.intake.refused(StateProblem::Untrusted) == 3);
  CHECK(f.intake.take(Sender::Server, false, f.state(), t0) == Step::Refused);
  CHECK(f.intake.refused(StateProblem::Malformed) == 1);
  CHECK(f.calls == 0);
  CHECK(f.intake.refusals_text() == "untrusted 3, malformed 1");
}

TEST_CASE("the handshake: a waiting state without the kart asks for an announce, one listing it answers it") {
  Fixture f;
  auto waiting = f.state();
  waiting.set_phase(proto::PHASE_WAITING);
  CHECK(f.intake.take(Sender::Unknown, true, waiting, t0) == Step::Announce);
  CHECK_FALSE(f.intake.answers_announce(waiting));
  waiting.add_joined(2);
  CHECK_FALSE(f.intake.answers_announce(waiting));
  waiting.add_joined(1);
  CHECK(f.intake.answers_announce(waiting));
  CHECK(f.intake.answers_announce(f.state()));  // the start, when the waiting state was lost
  auto bad = f.state();
  bad.mutable_karts(0)->set_speed(kNaN);
  CHECK_FALSE(f.intake.answers_announce(bad));  // a forged state never makes its writer the server
  CHECK(f.intake.take(Sender::Server, true, waiting, t0) == Step::Ignored);
  CHECK(f.calls == 0);
}
