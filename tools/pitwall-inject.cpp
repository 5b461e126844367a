// pitwall-inject --domain D: joins a running race and sends it bad input
// (a NaN control, a garbage payload, a control for an unknown kart, an
// out-of-range control), to show that the server rejects and counts them
// while the race goes on. With --flood RATE: from the start of the race to
// its end (at most --flood-seconds), RATE messages a second on random keys,
// in turn controls, plans and announces (a flood must change nothing).
// With --attack: an intruder (docs/security.md) that answers every state of
// the server, from its first running state to its final one, with announces
// of every kart, a control and a plan for kart --kart, a forged state (in
// turn PHASE_FINISHED, a huge tick, NaN speeds, huge lanes, NaN arc
// lengths) and every tenth time forged results. With --squat K,...: before
// the race, announces those karts from a participant that has nothing else,
// for --attack-seconds. --keystore/--identity join with an identity of a
// race's keystore (pitwall-keys): the intruder's writers that the
// identity's permissions refuse are reported and skipped, and an intruder
// that sees no state of the server (no credentials) forges blind, on a
// made-up state of kart --kart every 100 ms.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fmt/ranges.h>

#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include "common/cli.h"
#include "common/dds.h"
#include "common/log.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/results.pb.h"
#include "proto/world.pb.h"

namespace {

namespace dds = pitwall::dds;
using clock_type = std::chrono::steady_clock;

// One sender of a flood: its writers on the control, plan and announce
// topics and its own seed for the random keys.
struct FloodSender {
  FloodSender(dds::Participant& participant, uint32_t seed)
      : controls(participant, dds::Topic::Control),
        plans(participant, dds::Topic::Plan),
        announces(participant, dds::Topic::Announce),
        rng(seed) {}
  // Random keys, in turn controls, plans and announces, at `rate` a second
  // in 10 ms slices, until `over` or `seconds` passed; returns how many.
  uint64_t run(double rate, double seconds, const std::atomic<uint64_t>& tick, const std::atomic<bool>& over);
  dds::Writer controls, plans, announces;
  std::mt19937 rng;
};

uint64_t FloodSender::run(double rate, double seconds, const std::atomic<uint64_t>& tick,
                          const std::atomic<bool>& over) {
  pitwall::proto::Control c;
  pitwall::proto::Plan p;
  pitwall::proto::Announce a;
  const auto start = clock_type::now();
  constexpr auto slice = std::chrono::milliseconds(10);
  uint64_t sent = 0, slices = 0;
  for (auto next = start; !over && clock_type::now() - start < std::chrono::duration<double>(seconds); next += slice) {
    const auto due = static_cast<uint64_t>(rate * 0.01 * static_cast<double>(++slices));  // no remainder lost
    for (; sent < due; ++sent) {
      const uint32_t key = rng();
      if (sent % 3 == 0) {
        c.set_kart(key);
        c.set_tick(tick.load());
        controls.write(key, c);
      } else if (sent % 3 == 1) {
        p.set_kart(key);
        plans.write(key, p);
      } else {
        a.set_kart(key);
        announces.write(key, a);
      }
    }
    controls.flush();
    plans.flush();
    announces.flush();
    std::this_thread::sleep_until(next + slice);
  }
  return sent;
}

// A flood of `rate` messages a second on random keys from `threads`
// senders until the race is over or `seconds` passed; returns how many
// were sent.
uint64_t flood(dds::Participant& participant, dds::Reader& states, double rate, double seconds, uint64_t first_tick,
               int threads) {
  std::vector<std::unique_ptr<FloodSender>> senders;
  for (int i = 0; i < threads; ++i) senders.push_back(std::make_unique<FloodSender>(participant, 12345u + i));
  for (auto& s : senders) s->controls.wait_matched(1, std::chrono::seconds(5));
  std::atomic<uint64_t> tick{first_tick};
  std::atomic<bool> over{false};
  std::vector<uint64_t> sent(senders.size(), 0);
  const auto start = clock_type::now();
  {
    std::vector<std::jthread> running;
    for (size_t i = 0; i < senders.size(); ++i)
      running.emplace_back([&, i] { sent[i] = senders[i]->run(rate / threads, seconds, tick, over); });
    while (!over && clock_type::now() - start < std::chrono::duration<double>(seconds)) {
      states.take([&](const dds::Sample& s) {
        pitwall::proto::WorldState w;
        if (!s.parse(w)) return;
        if (w.phase() == pitwall::proto::PHASE_FINISHED) over = true;
        if (w.tick() > tick) tick = w.tick();
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    over = true;
  }
  uint64_t total = 0;
  for (auto n : sent) total += n;
  const double took = std::chrono::duration<double>(clock_type::now() - start).count();
  spdlog::info("flooded {} messages on random keys from {} threads in {:.2f} s ({:.0f} a second)", total, threads,
               took, static_cast<double>(total) / took);
  return total;
}

// ---- --attack: an intruder in a running race ------------------------------

// What the intruder sent.
struct Sent {
  uint64_t announces = 0, controls = 0, plans = 0, states = 0, results = 0;
};

// The forged states, in turn, one per state of the server: each must be
// refused by every agent (agents/state_intake.h).
pitwall::proto::WorldState forged_state(const pitwall::proto::WorldState& real, uint64_t n) {
  pitwall::proto::WorldState w = real;
  w.set_tick(real.tick() + 1);  // newer than the server's, as an agent that follows the highest tick would take it
  const double nan = std::numeric_limits<double>::quiet_NaN();
  switch (n % 5) {
    case 0:
      w.set_phase(pitwall::proto::PHASE_FINISHED);
      break;
    case 1:
      w.set_tick(uint64_t{1} << 50);
      w.set_time(static_cast<double>(w.tick()) * 0.01);
      break;
    case 2:
      for (auto& k : *w.mutable_karts()) k.set_speed(nan);
      break;
    case 3:
      for (auto& k : *w.mutable_karts()) k.set_lane(4000000000u);
      break;
    default:
      for (auto& k : *w.mutable_karts()) k.set_s(nan);
      break;
  }
  return w;
}

// Results that end the race with every kart DNF.
pitwall::proto::Results forged_results(const pitwall::proto::WorldState& real) {
  pitwall::proto::Results r;
  r.set_race("forged");
  r.set_completed(true);
  for (const auto& k : real.karts()) {
    auto* kr = r.add_karts();
    kr->set_kart(k.kart());
    kr->set_team(k.team());
    kr->set_controller("intruder");
  }
  return r;
}

// A plan for `victim` that would look far off its lane in the tables.
pitwall::proto::Plan forged_plan(const pitwall::proto::WorldState& real, uint32_t victim) {
  pitwall::proto::Plan p;
  p.set_kart(victim);
  p.set_tick(real.tick());
  p.set_effective_tick(real.tick());
  p.set_planner("intruder");
  for (const auto& k : real.karts()) {
    if (k.kart() != victim) continue;
    for (uint32_t i = 1; i <= 8; ++i) {
      auto* w = p.add_waypoints();
      w->set_passed(k.passed() + i);
      w->set_checkpoint(k.checkpoint());
      w->set_speed(30);
      w->set_x(k.x() + 1000.0);
      w->set_y(k.y() + 1000.0);
    }
  }
  return p;
}

// A writer, or nothing when DDS (access control) refuses to make it.
std::unique_ptr<dds::Writer> try_writer(dds::Participant& participant, dds::Topic t, bool reliable, int& refused) {
  try {
    return std::make_unique<dds::Writer>(participant, t, reliable);
  } catch (const std::runtime_error& e) {
    ++refused;
    spdlog::warn("{}", e.what());
    return nullptr;
  }
}

// Writes when the writer exists: 1 when written.
uint64_t send(const std::unique_ptr<dds::Writer>& w, uint32_t key, const google::protobuf::MessageLite& msg) {
  return w && w->write(key, msg) ? 1 : 0;
}

class Intruder {
 public:
  Intruder(dds::Participant& p, bool reliable_state, uint32_t victim)
      : controls_(try_writer(p, dds::Topic::Control, false, refused_)),
        plans_(try_writer(p, dds::Topic::Plan, false, refused_)),
        announces_(try_writer(p, dds::Topic::Announce, false, refused_)),
        states_(try_writer(p, dds::Topic::State, reliable_state, refused_)),
        results_(try_writer(p, dds::Topic::Results, false, refused_)),
        victim_(victim),
        own_(p.identity().kart()) {}

  // Everything an intruder sends for one state of the server.
  void on_state(const pitwall::proto::WorldState& real) {
    for (const auto& k : real.karts()) {
      if (own_ && k.kart() == *own_) continue;  // with kart K's identity: kart K is its own, not an attack
      pitwall::proto::Announce a;
      a.set_kart(k.kart());
      a.set_team(k.team());
      a.set_controller("intruder");
      sent_.announces += send(announces_, k.kart(), a);
    }
    pitwall::proto::Control c;
    c.set_kart(victim_);
    c.set_tick(real.tick());
    c.set_throttle(1.0);
    c.set_steer(1.0);  // full lock: into the wall
    sent_.controls += send(controls_, victim_, c);
    sent_.plans += send(plans_, victim_, forged_plan(real, victim_));
    sent_.states += send(states_, 0, forged_state(real, n_++));
    if (n_ % 10 == 1) sent_.results += send(results_, 0, forged_results(real));
  }
  const Sent& sent() const { return sent_; }
  int refused() const { return refused_; }

 private:
  int refused_ = 0;
  std::unique_ptr<dds::Writer> controls_, plans_, announces_, states_, results_;
  uint32_t victim_;
  std::optional<uint32_t> own_;
  uint64_t n_ = 0;
  Sent sent_;
};

// From the first running state of the server to its final one: on every
// state of the server's writer (the intruder's own forged states aside).
// With no state of the server within `blind_after` seconds: on a made-up
// state of the victim every 100 ms instead (an intruder without credentials).
int attack(dds::Participant& participant, dds::Reader& states, dds::WaitSet& ws, bool reliable_state, uint32_t victim,
           double seconds, double blind_after) {
  std::optional<dds_instance_handle_t> server;
  Intruder intruder(participant, reliable_state, victim);
  const auto start = clock_type::now();
  bool over = false, blind = false;
  uint64_t seen = 0;
  pitwall::proto::WorldState made_up;
  made_up.set_phase(pitwall::proto::PHASE_RUNNING);
  made_up.add_karts()->set_kart(victim);
  while (!over && clock_type::now() - start < std::chrono::duration<double>(seconds)) {
    ws.wait(std::chrono::milliseconds(100));
    if (!server && clock_type::now() - start > std::chrono::duration<double>(blind_after)) {
      if (!blind) spdlog::warn("no state of a server seen in {:.0f} s: forging blind", blind_after);
      blind = true;
      made_up.set_tick(made_up.tick() + 5);
      intruder.on_state(made_up);
    }
    states.take([&](const dds::Sample& s) {
      pitwall::proto::WorldState w;
      if (!s.parse(w)) return;
      if (!server && w.phase() == pitwall::proto::PHASE_RUNNING) server = s.writer;
      if (!server || s.writer != *server) return;
      if (w.phase() == pitwall::proto::PHASE_FINISHED) {
        over = true;
        return;
      }
      ++seen;
      intruder.on_state(w);
    });
  }
  const Sent& n = intruder.sent();
  spdlog::info(
      "attack: {} states of the server answered with {} announces, {} controls and {} plans for kart {}, "
      "{} forged states, {} forged results; as {}: {} writers refused by DDS",
      seen, n.announces, n.controls, n.plans, victim, n.states, n.results,
      participant.identity().secured() ? participant.identity().name : "an open participant", intruder.refused());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let reliable samples leave
  return seen > 0 || blind ? 0 : 1;
}

// ---- --squat: claim karts before their agents start --------------------

// Announces every kart of `karts` from a participant with nothing else (no
// control writer, no state reader) every 100 ms for `seconds`.
int squat(uint32_t domain, const dds::Identity& identity, const std::vector<uint32_t>& karts, double seconds) {
  dds::Participant participant(domain, "", identity);
  dds::Writer announces(participant, dds::Topic::Announce);
  const auto start = clock_type::now();
  uint64_t sent = 0;
  while (clock_type::now() - start < std::chrono::duration<double>(seconds)) {
    for (const uint32_t k : karts) {
      pitwall::proto::Announce a;
      a.set_kart(k);
      a.set_controller("squatter");
      sent += announces.write(k, a);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  spdlog::info("squat: {} announces of karts {} in {:.0f} s", sent, fmt::join(karts, ","), seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) try {
  CLI::App app{"pitwall fault injector: sends bad controls to a running race"};
  int domain = 0, rounds = 5;
  uint32_t kart = 1;
  bool reliable_state = true;
  double wait_s = 60, flood_rate = 0, flood_s = 60;
  int flood_threads = 4;
  pitwall::cli::add_domain(app, domain, "DDS domain of the race");
  app.add_option("--kart", kart, "kart id whose key carries the bad controls");
  app.add_option("--rounds", rounds, "how many times to send each kind");
  app.add_option("--wait", wait_s, "seconds to wait for the race to start");
  app.add_option("--reliable-state", reliable_state, "subscribe to state reliably (lockstep races)");
  app.add_option("--flood", flood_rate, "messages a second on random keys from the start to the end of the race")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--flood-seconds", flood_s, "longest flood")->check(CLI::Range(0.0, 3600.0));
  app.add_option("--flood-threads", flood_threads, "threads that send the flood, each its share of the rate")
      ->check(CLI::Range(1, 64));
  bool attack_race = false;
  std::vector<uint32_t> squat_karts;
  double attack_s = 300;
  app.add_flag("--attack", attack_race, "an intruder for the whole race (victim: --kart)");
  app.add_option("--squat", squat_karts, "announce these karts before their agents start")->delimiter(',');
  app.add_option("--attack-seconds", attack_s, "longest attack or squat")->check(CLI::Range(0.0, 3600.0));
  dds::Identity identity;
  app.add_option("--keystore", identity.keystore, "join with an identity of this keystore (pitwall-keys)");
  app.add_option("--identity", identity.name, "that identity: server, kart.K, spectator (default)")
      ->needs("--keystore");
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("inject");
  if (identity.secured() && identity.name.empty()) identity.name = dds::kSpectatorIdentity;
  if (!squat_karts.empty()) return squat(static_cast<uint32_t>(domain), identity, squat_karts, attack_s);
  dds::Participant participant(static_cast<uint32_t>(domain), "", identity);
  // Many small samples a packet. Cyclone applies this to the domains that
  // exist when it is called: after the participant, never before.
  if (flood_rate > 0) dds_write_set_batch(true);
  dds::Reader states(participant, dds::Topic::State, reliable_state);
  dds::WaitSet ws(participant);
  ws.attach(states);
  if (attack_race) return attack(participant, states, ws, reliable_state, kart, attack_s, wait_s);
  dds::Writer controls(participant, dds::Topic::Control);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  uint64_t tick = 0;
  bool running = false;
  while (!running && std::chrono::steady_clock::now() < deadline) {
    ws.wait(std::chrono::milliseconds(100));
    states.take([&](const dds::Sample& s) {
      pitwall::proto::WorldState w;
      if (s.parse(w) && w.phase() == pitwall::proto::PHASE_RUNNING && (flood_rate > 0 || w.tick() > 50)) {
        running = true;
        tick = w.tick();
      }
    });
  }
  if (!running) {
    spdlog::error("no running race seen on domain {}", domain);
    return 1;
  }
  if (flood_rate > 0) return flood(participant, states, flood_rate, flood_s, tick, flood_threads) > 0 ? 0 : 1;
  controls.wait_matched(1, std::chrono::seconds(5));
  for (int r = 0; r < rounds; ++r) {
    pitwall::proto::Control c;
    c.set_kart(kart);
    c.set_tick(tick);
    c.set_throttle(std::numeric_limits<double>::quiet_NaN());
    controls.write(kart, c);                                      // non-finite
    controls.write_raw(kart, std::string("\x0a\x7fgarbage", 9));  // does not parse
    c.set_throttle(0.5);
    c.set_steer(7.0);
    controls.write(kart, c);  // out of range
    c.set_kart(999);
    c.set_steer(0.0);
    controls.write(999, c);  // unknown kart
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  spdlog::info("sent {} rounds of bad controls on domain {}", rounds, domain);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let reliable samples leave
  return 0;
} catch (const std::exception& e) {
  spdlog::error("{}", e.what());
  return 1;
}
