#include "agents/agent.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>

#include "agents/control_loop.h"
#include "common/config.h"
#include "common/dds.h"
#include "proto/control.pb.h"
#include "proto/results.pb.h"
#include "proto/world.pb.h"

namespace pitwall {

int run_agent(const proto::RaceConfig& config, const Track& track, const AgentOptions& options) {
  using clock = std::chrono::steady_clock;
  const int index = kart_index(config, options.kart_id);
  if (index < 0) {
    spdlog::error("kart {} is not in the race config", options.kart_id);
    return 1;
  }
  const auto& kart = config.karts(index);
  const bool lockstep = config.mode() == proto::MODE_LOCKSTEP;

  dds::Participant participant(config.transport().domain(), config.transport().cyclone_config());
  dds::Reader states(participant, dds::Topic::State, lockstep);
  dds::Reader results(participant, dds::Topic::Results);
  dds::Writer controls(participant, dds::Topic::Control);
  dds::Writer plans(participant, dds::Topic::Plan);
  dds::Writer announce(participant, dds::Topic::Announce);
  dds::WaitSet waitset(participant);
  waitset.attach(states);
  waitset.attach(results);

  ControlLoop loop(make_controller(track, config, index), config, index,
                   [&](const proto::Plan& plan) { plans.write(kart.id(), plan); });

  proto::Announce hello;
  hello.set_kart(kart.id());
  hello.set_team(kart.team());
  hello.set_controller(kart.controller());
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  hello.set_host(host);
  hello.set_pid(static_cast<uint32_t>(getpid()));
  announce.write(kart.id(), hello);
  spdlog::info("kart {} ({}, team {}) joining domain {}{}", kart.id(), kart.controller(), kart.team(),
               config.transport().domain(), loop.hierarchical() ? ", hierarchical" : "");

  const auto join_deadline = clock::now() + std::chrono::duration<double>(config.timing().join_timeout_s() + options.server_timeout_s);
  auto last_state = clock::now();
  bool running = false, done = false;
  int64_t last_tick = -1;
  proto::WorldState state;
  proto::Control control;
  control.set_kart(kart.id());
  uint64_t answered = 0;

  while (!done) {
    waitset.wait(std::chrono::milliseconds(200));
    results.take([&](const dds::Sample&) { done = true; });
    states.take([&](const dds::Sample& sample) {
      if (done || !sample.parse(state)) return;
      last_state = clock::now();
      if (state.phase() == proto::PHASE_WAITING) {
        bool listed = false;
        for (auto id : state.joined()) listed |= id == kart.id();
        if (!listed) announce.write(kart.id(), hello);  // the server may have missed us
        return;
      }
      if (state.phase() == proto::PHASE_FINISHED) {
        done = true;
        return;
      }
      if (static_cast<int64_t>(state.tick()) <= last_tick) return;
      if (!running) spdlog::info("race started");
      running = true;
      last_tick = static_cast<int64_t>(state.tick());
      if (state.karts(index).finished() || state.karts(index).dnf()) return;
      const Command cmd = loop.on_state(state);
      control.set_tick(state.tick());
      control.set_throttle(cmd.throttle);
      control.set_steer(cmd.steer);
      controls.write(kart.id(), control);
      ++answered;
    });
    const auto now = clock::now();
    if (!running && now > join_deadline) {
      spdlog::error("no race started within {:.0f} s", config.timing().join_timeout_s() + options.server_timeout_s);
      return 3;
    }
    if (running && !done && now - last_state > std::chrono::duration<double>(options.server_timeout_s)) {
      spdlog::error("no state from the server for {:.0f} s: giving up", options.server_timeout_s);
      return 3;
    }
  }
  spdlog::info("race over after {} controls, {} plans", answered, loop.plans_made());
  return 0;
}

}  // namespace pitwall
