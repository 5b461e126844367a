#include "agents/agent.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "agents/control_loop.h"
#include "common/config.h"
#include "common/dds.h"
#include "proto/control.pb.h"
#include "proto/results.pb.h"
#include "proto/world.pb.h"

namespace pitwall {
namespace {

using clock = std::chrono::steady_clock;

// The agent's control path: every state sample is handled as it arrives, on
// the DDS receive thread (the agent's control thread; one wake-up less per
// tick than handing it over), while the main thread watches for the end.
// The state reader keeps only the newest state, so an agent that was held up
// answers the newest one (no backlog); a state it already answered (the
// server publishes it again while it waits) gets the same control again.
// The control writer's automatic liveliness (dds::kLivelinessLease) tells
// the server that this process runs.
class Agent {
 public:
  Agent(const proto::RaceConfig& config, const Track& track, int index)
      : config_(config),
        kart_(config.karts(index)),
        index_(index),
        participant_(config.transport().domain(), config.transport().cyclone_config()),
        results_(participant_, dds::Topic::Results),
        controls_(participant_, dds::Topic::Control),
        plans_(participant_, dds::Topic::Plan),
        announce_(participant_, dds::Topic::Announce),
        waitset_(participant_),
        loop_(make_controller(track, config, index), config, index,
              [this](const proto::Plan& plan) { plans_.write(kart_.id(), plan); }) {
    waitset_.attach(results_);
    hello_.set_kart(kart_.id());
    hello_.set_team(kart_.team());
    hello_.set_controller(kart_.controller());
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    hello_.set_host(host);
    hello_.set_pid(static_cast<uint32_t>(getpid()));
    control_.set_kart(kart_.id());
    // Last, so no callback sees a half-built agent.
    states_ = std::make_unique<dds::Reader>(participant_, dds::Topic::State, config.mode() == proto::MODE_LOCKSTEP,
                                            [this](dds::Reader& r) { on_states(r); });
  }

  int run(const AgentOptions& options) {
    announce_.write(kart_.id(), hello_);
    spdlog::info("kart {} ({}, team {}) joining domain {}{}", kart_.id(), kart_.controller(), kart_.team(),
                 config_.transport().domain(), loop_.hierarchical() ? ", hierarchical" : "");
    const auto join_deadline =
        clock::now() + std::chrono::duration<double>(config_.timing().join_timeout_s() + options.server_timeout_s);
    const auto server_timeout = std::chrono::duration<double>(options.server_timeout_s);
    while (!done_) {
      waitset_.wait(std::chrono::milliseconds(100));
      results_.take([&](const dds::Sample&) { done_ = true; });
      const auto now = clock::now();
      if (!running_ && now > join_deadline) {
        spdlog::error("no race started within {:.0f} s", config_.timing().join_timeout_s() + options.server_timeout_s);
        return 3;
      }
      const auto last = clock::time_point(clock::duration(last_state_.load()));
      if (running_ && !done_ && now - last > server_timeout) {
        spdlog::error("no state from the server for {:.0f} s: giving up", options.server_timeout_s);
        return 3;
      }
    }
    states_.reset();  // waits for a callback in progress
    spdlog::info("race over after {} controls, {} plans", answered_, loop_.plans_made());
    return 0;
  }

 private:
  void on_states(dds::Reader& reader) {
    reader.take([&](const dds::Sample& sample) {
      if (done_ || !sample.parse(state_)) return;
      last_state_ = clock::now().time_since_epoch().count();
      if (state_.phase() == proto::PHASE_WAITING) {
        bool listed = false;
        for (auto id : state_.joined()) listed |= id == kart_.id();
        if (!listed) announce_.write(kart_.id(), hello_);  // the server may have missed us
        return;
      }
      if (state_.phase() == proto::PHASE_FINISHED) {
        done_ = true;
        waitset_.wake();
        return;
      }
      if (static_cast<int64_t>(state_.tick()) == last_tick_ && answered_ > 0 && control_.tick() == state_.tick()) {
        controls_.write(kart_.id(), control_);  // the server asks again (it may have lost our answer)
        return;
      }
      if (static_cast<int64_t>(state_.tick()) <= last_tick_ || index_ >= state_.karts_size()) return;
      if (!running_) spdlog::info("race started");
      running_ = true;
      last_tick_ = static_cast<int64_t>(state_.tick());
      if (state_.karts(index_).finished() || state_.karts(index_).dnf()) return;
      const Controls cmd = loop_.on_state(state_);
      control_.set_tick(state_.tick());
      control_.set_throttle(cmd.throttle);
      control_.set_steer(cmd.steer);
      controls_.write(kart_.id(), control_);
      ++answered_;
    });
  }

  const proto::RaceConfig& config_;
  const proto::KartConfig& kart_;
  int index_;
  dds::Participant participant_;
  dds::Reader results_;
  dds::Writer controls_;
  dds::Writer plans_;
  dds::Writer announce_;
  dds::WaitSet waitset_;
  ControlLoop loop_;
  proto::Announce hello_;
  // Touched by the receive thread only:
  proto::WorldState state_;
  proto::Control control_;
  int64_t last_tick_ = -1;
  uint64_t answered_ = 0;
  // Shared with the main thread:
  std::atomic<bool> done_{false}, running_{false};
  std::atomic<clock::rep> last_state_{clock::now().time_since_epoch().count()};
  std::unique_ptr<dds::Reader> states_;
};

}  // namespace

int run_agent(const proto::RaceConfig& config, const Track& track, const AgentOptions& options) {
  const int index = kart_index(config, options.kart_id);
  if (index < 0) {
    spdlog::error("kart {} is not in the race config", options.kart_id);
    return 1;
  }
  Agent agent(config, track, index);
  return agent.run(options);
}

}  // namespace pitwall
