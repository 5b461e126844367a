#include "agents/agent.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "common/log.h"

#include "agents/control_loop.h"
#include "agents/state_intake.h"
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
// Trust: the agent answers one server, the writer of the first state that
// answered its announce (a valid waiting state listing its kart, or the
// first running state) and whose participant reads its announces; it takes
// states only from that writer and results only from that participant.
// Every state is validated before the controller sees it (StateIntake).
class Agent {
 public:
  Agent(const proto::RaceConfig& config, const Track& track, int index)
      : config_(config),
        kart_(config.karts(index)),
        participant_(config.transport().domain(), config.transport().cyclone_config(),
                     dds::race_identity(config, dds::kart_partition(kart_.id()))),
        results_(participant_, dds::Topic::Results),
        controls_(participant_, dds::Topic::Control),
        plans_(participant_, dds::Topic::Plan),
        announce_(participant_, dds::Topic::Announce),
        waitset_(participant_),
        loop_(make_controller(track, config, index), config, index,
              [this](const proto::Plan& plan) { plans_.write(kart_.id(), plan); }),
        intake_(config, track, index, [this](const proto::WorldState& s) { return loop_.on_state(s); }) {
    waitset_.attach(results_);
    hello_.set_kart(kart_.id());
    hello_.set_team(kart_.team());
    hello_.set_controller(kart_.controller());
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    hello_.set_host(host);
    hello_.set_pid(static_cast<uint32_t>(getpid()));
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
      results_.take([&](const dds::Sample& s) { take_results(s); });
      const auto now = clock::now();
      const bool running = running_;
      if (!running && now > join_deadline) {
        spdlog::error("no race started within {:.0f} s", config_.timing().join_timeout_s() + options.server_timeout_s);
        return 3;
      }
      const auto last = clock::time_point(clock::duration(last_state_.load()));
      if (running && !done_ && now - last > server_timeout) {
        spdlog::error("no state from the server for {:.0f} s: giving up", options.server_timeout_s);
        return 3;
      }
    }
    states_.reset();  // waits for a callback in progress
    const std::string refused = intake_.refusals_text();
    spdlog::info("race over after {} controls, {} plans; refused {} states{}{}, {} results from others",
                 intake_.answered(), loop_.plans_made(), intake_.refused_total(), refused.empty() ? "" : ": ", refused,
                 untrusted_results_);
    return 0;
  }

 private:
  // Results end the race only when they come from the trusted server.
  void take_results(const dds::Sample& s) {
    const auto from = results_.writer_participant(s.writer);
    std::lock_guard lock(server_mutex_);
    if (server_ && from == server_participant_) {
      done_ = true;
      return;
    }
    ++untrusted_results_;
    if (untrusted_log_.allow())
      spdlog::warn("kart {}: refused results from a participant that is not the server ({} so far)", kart_.id(),
                   untrusted_results_);
  }

  // Trusts the writer of `sample` as the server when its state answers our
  // announce and its participant reads our announces. Receive thread.
  void maybe_trust(dds::Reader& reader, const dds::Sample& sample) {
    if (!intake_.answers_announce(state_)) return;
    const auto participant = reader.writer_participant(sample.writer);
    if (!participant) return;
    const auto readers = announce_.matched_participants();
    if (std::find(readers.begin(), readers.end(), *participant) == readers.end()) return;
    std::lock_guard lock(server_mutex_);
    server_ = true;
    server_writer_ = sample.writer;
    server_participant_ = *participant;
    spdlog::info("kart {}: the server is the state writer {:x}", kart_.id(), sample.writer);
  }

  void on_states(dds::Reader& reader) {
    reader.take([&](const dds::Sample& sample) {
      if (done_) return;
      const bool parsed = sample.parse(state_);
      if (parsed && !server_) maybe_trust(reader, sample);
      using Sender = StateIntake::Sender;
      const Sender sender = !server_                          ? Sender::Unknown
                            : sample.writer == server_writer_ ? Sender::Server
                                                              : Sender::Other;
      const auto step = intake_.take(sender, parsed, state_, clock::now());
      if (step != StateIntake::Step::Refused && sender == Sender::Server)
        last_state_ = clock::now().time_since_epoch().count();
      if (!running_ && intake_.running()) {
        spdlog::info("race started");
        running_ = true;
      }
      act(step);
    });
  }

  void act(StateIntake::Step step) {
    switch (step) {
      case StateIntake::Step::Announce:
        announce_.write(kart_.id(), hello_);  // the server may have missed us
        break;
      case StateIntake::Step::Finished:
        done_ = true;
        waitset_.wake();
        break;
      case StateIntake::Step::Repeat:  // the server asks again (it may have lost our answer)
      case StateIntake::Step::Answered:
        controls_.write(kart_.id(), intake_.control());
        break;
      case StateIntake::Step::Ignored:
      case StateIntake::Step::Refused:
        break;
    }
  }

  const proto::RaceConfig& config_;
  const proto::KartConfig& kart_;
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
  StateIntake intake_;
  // The trusted server (set once, on the receive thread):
  std::atomic<bool> server_{false};
  dds_instance_handle_t server_writer_ = 0;
  dds::Guid server_participant_{};
  std::mutex server_mutex_;  // server_participant_ for the main thread
  // Main thread only:
  uint64_t untrusted_results_ = 0;
  RateLimit untrusted_log_{10, 1000};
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
