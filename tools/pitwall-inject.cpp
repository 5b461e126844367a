// pitwall-inject --domain D: joins a running race and sends it bad input
// (a NaN control, a garbage payload, a control for an unknown kart, an
// out-of-range control), to show that the server rejects and counts them
// while the race goes on.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "common/cli.h"
#include "common/dds.h"
#include "common/log.h"
#include "proto/control.pb.h"
#include "proto/world.pb.h"

int main(int argc, char** argv) {
  CLI::App app{"pitwall fault injector: sends bad controls to a running race"};
  int domain = 0, rounds = 5;
  uint32_t kart = 1;
  bool reliable_state = true;
  double wait_s = 60;
  pitwall::cli::add_domain(app, domain, "DDS domain of the race");
  app.add_option("--kart", kart, "kart id whose key carries the bad controls");
  app.add_option("--rounds", rounds, "how many times to send each kind");
  app.add_option("--wait", wait_s, "seconds to wait for the race to start");
  app.add_option("--reliable-state", reliable_state, "subscribe to state reliably (lockstep races)");
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("inject");
  namespace dds = pitwall::dds;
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
      if (s.parse(w) && w.phase() == pitwall::proto::PHASE_RUNNING && w.tick() > 50) {
        running = true;
        tick = w.tick();
      }
    });
  }
  if (!running) {
    spdlog::error("no running race seen on domain {}", domain);
    return 1;
  }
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
}
