// pitwall-inject --domain D: joins a running race and sends it bad input
// (a NaN control, a garbage payload, a control for an unknown kart, an
// out-of-range control), to show that the server rejects and counts them
// while the race goes on. With --flood RATE: from the start of the race to
// its end (at most --flood-seconds), RATE messages a second on random keys,
// in turn controls, plans and announces (a flood must change nothing).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "common/cli.h"
#include "common/dds.h"
#include "common/log.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"

namespace {

namespace dds = pitwall::dds;
using clock_type = std::chrono::steady_clock;

// Random keys on the control, plan and announce topics at `rate` a second
// until the race is over or `seconds` passed; returns how many were sent.
uint64_t flood(dds::Participant& participant, dds::Reader& states, double rate, double seconds, uint64_t tick) {
  dds::Writer controls(participant, dds::Topic::Control), plans(participant, dds::Topic::Plan),
      announces(participant, dds::Topic::Announce);
  controls.wait_matched(1, std::chrono::seconds(5));
  std::mt19937 rng(12345);
  pitwall::proto::Control c;
  pitwall::proto::Plan p;
  pitwall::proto::Announce a;
  const auto start = clock_type::now();
  constexpr auto slice = std::chrono::milliseconds(10);
  const auto per_slice = static_cast<uint64_t>(rate * 0.01);
  uint64_t sent = 0;
  bool over = false;
  for (auto next = start; !over && clock_type::now() - start < std::chrono::duration<double>(seconds); next += slice) {
    for (uint64_t i = 0; i < per_slice; ++i, ++sent) {
      const uint32_t key = rng();
      if (sent % 3 == 0) {
        c.set_kart(key);
        c.set_tick(tick);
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
    states.take([&](const dds::Sample& s) {
      pitwall::proto::WorldState w;
      if (s.parse(w) && w.phase() == pitwall::proto::PHASE_FINISHED) over = true;
      if (w.tick() > tick) tick = w.tick();
    });
    std::this_thread::sleep_until(next + slice);
  }
  const double took = std::chrono::duration<double>(clock_type::now() - start).count();
  spdlog::info("flooded {} messages on random keys in {:.2f} s ({:.0f} a second)", sent, took,
               static_cast<double>(sent) / took);
  return sent;
}

}  // namespace

int main(int argc, char** argv) try {
  CLI::App app{"pitwall fault injector: sends bad controls to a running race"};
  int domain = 0, rounds = 5;
  uint32_t kart = 1;
  bool reliable_state = true;
  double wait_s = 60, flood_rate = 0, flood_s = 60;
  pitwall::cli::add_domain(app, domain, "DDS domain of the race");
  app.add_option("--kart", kart, "kart id whose key carries the bad controls");
  app.add_option("--rounds", rounds, "how many times to send each kind");
  app.add_option("--wait", wait_s, "seconds to wait for the race to start");
  app.add_option("--reliable-state", reliable_state, "subscribe to state reliably (lockstep races)");
  app.add_option("--flood", flood_rate, "messages a second on random keys from the start to the end of the race")
      ->check(CLI::Range(0.0, 1e7));
  app.add_option("--flood-seconds", flood_s, "longest flood")->check(CLI::Range(0.0, 3600.0));
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("inject");
  if (flood_rate > 0) dds_write_set_batch(true);  // many small samples a packet
  dds::Participant participant(static_cast<uint32_t>(domain), "");
  dds::Reader states(participant, dds::Topic::State, reliable_state);
  dds::Writer controls(participant, dds::Topic::Control);
  dds::WaitSet ws(participant);
  ws.attach(states);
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
  if (flood_rate > 0) return flood(participant, states, flood_rate, flood_s, tick) > 0 ? 0 : 1;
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
