// The DDS loop around the server core: waits, takes samples, hands controls
// to the control desk, steps the simulation, publishes; the recorder keeps
// the replay, logs and results.
#include "server/race_server.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "common/config.h"
#include "common/dds.h"
#include "common/log.h"
#include "common/track_info.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"
#include "server/control_desk.h"
#include "server/race_sim.h"
#include "server/recorder.h"

namespace pitwall {
namespace {

using clock = std::chrono::steady_clock;

double seconds_since(clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); }

// Announces and plans refused (controls: the desk counts them).
struct Refused {
  uint64_t malformed_announce = 0, unknown_kart_announce = 0, malformed_plan = 0, unknown_kart_plan = 0;
  uint64_t total() const { return malformed_announce + unknown_kart_announce + malformed_plan + unknown_kart_plan; }
};

class Server {
 public:
  Server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options)
      : config_(config),
        track_(track),
        lockstep_(config.mode() == proto::MODE_LOCKSTEP),
        sim_(track, config),
        desk_(config_),
        recorder_(config_, track, options),
        participant_(config.transport().domain(), config.transport().cyclone_config()),
        state_writer_(participant_, dds::Topic::State, lockstep_),
        results_writer_(participant_, dds::Topic::Results),
        track_writer_(participant_, dds::Topic::Track),
        events_writer_(participant_, dds::Topic::Events),
        announce_reader_(participant_, dds::Topic::Announce),
        plan_reader_(participant_, dds::Topic::Plan),
        waitset_(participant_) {
    waitset_.attach(announce_reader_);
    waitset_.attach(plan_reader_);
    // Controls are handled on the DDS receive thread as they arrive (one
    // wake-up less per control); everything they touch is under mutex_.
    control_reader_ = std::make_unique<dds::Reader>(participant_, dds::Topic::Control, false, [this](dds::Reader& r) {
      std::lock_guard lock(mutex_);
      r.take([&](const dds::Sample& s) { handle_control(s); });
      if (lockstep_ && desk_.all_arrived()) arrived_.notify_one();
    });
  }

  ServerExit run(proto::Results& results) {
    const auto wall_start = clock::now();
    publish_track();
    if (!join()) {
      results = sim_.results();
      results.set_completed(false);
      results.set_error(join_error_);
      finish(results, wall_start);
      return kServerNeverStarted;
    }
    spdlog::info("all {} karts joined: race starts ({} mode, {} laps of {})", sim_.num_karts(),
                 lockstep_ ? "lockstep" : "real-time", config_.laps(), track_.name());
    if (lockstep_)
      run_lockstep();
    else
      run_realtime();
    results = sim_.results();
    finish(results, wall_start);
    return kServerOk;
  }

 private:
  // ---- joining -----------------------------------------------------------
  // The track for every client, before anyone joins (transient-local: late
  // readers get it too).
  void publish_track() {
    const auto line = racing_line_beside(config_.track(), track_);
    const auto info = make_track_info(track_, config_, line ? &*line : nullptr);
    track_writer_.write(0, info);
    spdlog::info("published track {} ({} checkpoints, {} lanes, L = {}, {})", track_.name(), info.checkpoints_size(),
                 info.lane_offsets_size(), info.lane_change_limit(), line ? "with its racing line" : "no racing line");
  }

  bool join() {
    const auto start = clock::now();
    auto last_waiting = clock::time_point{};
    const int n = sim_.num_karts();
    while (static_cast<int>(joined_.size()) < n) {
      if (seconds_since(start) > config_.timing().join_timeout_s()) {
        join_error_ = "race never started: karts " + missing_karts() + " did not join within " +
                      std::to_string(static_cast<int>(config_.timing().join_timeout_s())) + " s";
        spdlog::error("{}", join_error_);
        return false;
      }
      if (clock::now() - last_waiting > std::chrono::milliseconds(100)) {
        publish_waiting();
        last_waiting = clock::now();
      }
      waitset_.wait(std::chrono::milliseconds(50));
      take_announces();
      plan_reader_.take([](const dds::Sample&) {});
    }
    // Early samples are lost unless every agent's state reader is matched.
    if (!state_writer_.wait_matched(n, std::chrono::seconds(5)))
      spdlog::warn("only {} of {} state readers matched", state_writer_.matched(), n);
    publish_waiting();
    return true;
  }

  std::string missing_karts() const {
    std::string missing;
    for (const auto& k : config_.karts())
      if (!joined_.count(k.id())) missing += (missing.empty() ? "" : ", ") + std::to_string(k.id());
    return missing;
  }

  void take_announces() {
    announce_reader_.take([&](const dds::Sample& s) {
      proto::Announce a;
      if (!s.parse(a) || a.kart() != s.kart) {
        ++refused_.malformed_announce;
        if (bad_log_.allow()) spdlog::warn("malformed announce (key {})", s.kart);
        return;
      }
      const int i = kart_index(config_, a.kart());
      if (i < 0) {
        ++refused_.unknown_kart_announce;
        if (bad_log_.allow()) spdlog::warn("announce from kart {} which is not in the race", a.kart());
        return;
      }
      if (a.team() != config_.karts(i).team())
        spdlog::warn("kart {} announces team {} but the config says {}", a.kart(), a.team(), config_.karts(i).team());
      if (joined_.insert(a.kart()).second)
        spdlog::info("kart {} joined: {} on {} (pid {})", a.kart(), a.controller(), a.host(), a.pid());
    });
  }

  void publish_waiting() {
    proto::WorldState w;
    sim_.fill_state(w);
    w.set_phase(proto::PHASE_WAITING);
    for (auto id : joined_) w.add_joined(id);
    state_writer_.write(0, w);
  }

  // ---- controls and plans ------------------------------------------------
  // One control sample, on the receive thread with mutex_ held.
  void handle_control(const dds::Sample& s) {
    proto::Control c;
    const bool parsed = s.parse(c);
    const auto now = clock::now();
    const auto offer = desk_.offer(parsed, c, s.kart, now, tick_now_.load());
    if (offer.new_tick) recorder_.answered(c.tick(), now);
    if (offer.notice) events_writer_.write(offer.notice->kart(), *offer.notice);
  }

  // What the desk says to do this tick. mutex_ held.
  void act(const std::vector<sim::Action>& actions) {
    for (const auto& a : actions) {
      if (a.kind == sim::Action::Apply)
        apply(a.kart, a.control);
      else
        slow_down(a.kart);
    }
  }

  void slow_down(size_t k) {
    const int i = static_cast<int>(k);
    const auto safe = sim::slow_down_control(config_.karts(i).id(), sim_.tick(), sim_.physics().state(i).speed);
    const auto& now = sim_.control(i);
    if (now.throttle != safe.throttle() || now.steer != 0.0) apply(k, safe);
  }

  void apply(size_t k, const proto::Control& c) {
    sim_.set_control(static_cast<int>(k), Controls{c.throttle(), c.steer()});
    recorder_.control(c);
  }

  void take_plans() {
    plan_reader_.take([&](const dds::Sample& s) {
      proto::Plan p;
      if (!s.parse(p) || p.kart() != s.kart) {
        ++refused_.malformed_plan;
        if (bad_log_.allow()) spdlog::warn("rejected malformed plan (key {})", s.kart);
        return;
      }
      if (kart_index(config_, p.kart()) < 0) {
        ++refused_.unknown_kart_plan;
        if (bad_log_.allow()) spdlog::warn("rejected plan from kart {} which is not in the race", p.kart());
        return;
      }
      recorder_.plan(std::move(p));
    });
  }

  // ---- stepping ----------------------------------------------------------
  std::vector<bool> racing() const {
    std::vector<bool> out(static_cast<size_t>(sim_.num_karts()));
    for (int i = 0; i < sim_.num_karts(); ++i) {
      const auto& r = sim_.referee().kart(i);
      out[static_cast<size_t>(i)] = !r.finished && !r.dnf;
    }
    return out;
  }

  void step_once() {
    const auto& events = sim_.step();
    tick_now_.store(sim_.tick());
    for (const auto& e : events) {
      events_writer_.write(e.kart(), e);
      *unsent_events_.Add() = e;
    }
    recorder_.step(sim_, events);
  }

  void publish_state() {
    proto::WorldState w;
    sim_.fill_state(w);
    w.mutable_events()->Swap(&unsent_events_);
    unsent_events_.Clear();
    {
      std::lock_guard lock(mutex_);
      recorder_.published(sim_.tick(), clock::now());
      for (const auto& e : desk_.due_notices(clock::now())) events_writer_.write(e.kart(), e);
    }
    state_writer_.write(0, w);
  }

  void run_lockstep() {
    const int per_state = ticks_per_state(config_);
    const auto timeout = std::chrono::duration_cast<clock::duration>(
        std::chrono::duration<double>(config_.timing().control_timeout_s()));
    const uint64_t lag = static_cast<uint64_t>(per_state) * 5;
    while (!sim_.over()) {
      const uint64_t tick = sim_.tick();
      {
        std::lock_guard lock(mutex_);
        desk_.update_racing(tick, racing());
        desk_.open_tick(tick);
      }
      publish_state();
      {
        std::unique_lock lock(mutex_);
        arrived_.wait_until(lock, clock::now() + timeout, [&] { return desk_.all_arrived(); });
        act(desk_.close_tick());
      }
      take_plans();
      if (tick >= lag) recorder_.flush_plans(tick - lag, desk_.karts());
      for (int t = 0; t < per_state && !sim_.over(); ++t) step_once();
    }
  }

  void run_realtime() {
    const int per_state = ticks_per_state(config_);
    const auto dt = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(physics_dt(config_)));
    const auto start = clock::now();
    {
      std::lock_guard lock(mutex_);
      desk_.start(start);
      desk_.update_racing(sim_.tick(), racing());
    }
    publish_state();
    for (uint64_t n = 1; !sim_.over(); ++n) {
      take_plans();
      std::this_thread::sleep_until(start + dt * static_cast<long>(n));
      {
        std::lock_guard lock(mutex_);
        act(desk_.due(clock::now()));
        recorder_.flush_plans(sim_.tick(), desk_.karts());
        step_once();
        desk_.update_racing(sim_.tick(), racing());
      }
      if (sim_.tick() % static_cast<uint64_t>(per_state) == 0) publish_state();
    }
  }

  // ---- the end -----------------------------------------------------------
  void finish(proto::Results& results, clock::time_point wall_start) {
    control_reader_.reset();  // no more callbacks
    for (const auto& e : desk_.drain_notices()) events_writer_.write(e.kart(), e);
    fill_rejections(results);
    if (config_.has_name()) results.set_race(config_.name());
    take_plans();
    desk_.end(sim_.tick());
    recorder_.flush_plans(UINT64_MAX, desk_.karts());
    recorder_.close(results, seconds_since(wall_start));
    publish_final(results);
    recorder_.write_results_json(results);
    wait_for_acks();
    spdlog::info("race {} after {:.1f} s race time, {:.2f} s wall time; {} bad messages rejected",
                 results.completed() ? "finished" : "stopped", results.race_time(), results.wall_time(),
                 desk_.refused() + refused_.total());
  }

  void fill_rejections(proto::Results& results) const {
    auto* rej = results.mutable_rejected();
    desk_.fill(*rej);
    rej->set_malformed_announce(refused_.malformed_announce);
    rej->set_unknown_kart_announce(refused_.unknown_kart_announce);
    rej->set_malformed_plan(refused_.malformed_plan);
    rej->set_unknown_kart_plan(refused_.unknown_kart_plan);
    for (auto& kr : *results.mutable_karts()) {
      const int i = kart_index(config_, kr.kart());
      if (i >= 0) kr.set_late_controls(static_cast<uint32_t>(desk_.karts()[static_cast<size_t>(i)].late));
    }
  }

  // Tell the agents, then the world.
  void publish_final(const proto::Results& results) {
    proto::WorldState w;
    sim_.fill_state(w);
    w.set_phase(proto::PHASE_FINISHED);
    w.mutable_events()->Swap(&unsent_events_);
    for (int i = 0; i < 3; ++i) state_writer_.write(0, w);
    results_writer_.write(0, results);
  }

  // Give the samples time to leave before the participant goes away: until
  // the agents acknowledged the final state (reliable in lockstep; on a
  // loaded machine 300 ms was sometimes not enough and an agent waited in
  // vain for the end), at least 300 ms (best effort in real time).
  void wait_for_acks() {
    const auto acked_until = clock::now() + std::chrono::milliseconds(300);
    if (!state_writer_.wait_for_acks(std::chrono::seconds(3)) ||
        !results_writer_.wait_for_acks(std::chrono::seconds(1)) ||
        !events_writer_.wait_for_acks(std::chrono::seconds(1)))
      spdlog::warn("not every agent acknowledged the final state within 3 s");
    std::this_thread::sleep_until(acked_until);
  }

  proto::RaceConfig config_;
  const Track& track_;
  bool lockstep_;
  sim::RaceSim sim_;
  sim::ControlDesk desk_;   // mutex_
  sim::Recorder recorder_;  // mutex_ for the latency figures
  dds::Participant participant_;
  dds::Writer state_writer_;
  dds::Writer results_writer_;
  dds::Writer track_writer_;
  dds::Writer events_writer_;  // every referee event and CONTROL_REJECTED, one per sample
  dds::Reader announce_reader_;
  dds::Reader plan_reader_;
  dds::WaitSet waitset_;
  std::set<uint32_t> joined_;
  std::string join_error_;
  Refused refused_;
  RateLimit bad_log_;
  google::protobuf::RepeatedPtrField<proto::Event> unsent_events_;
  std::atomic<uint64_t> tick_now_{0};            // the sim's tick, for events raised on the receive thread
  std::mutex mutex_;                             // guards the control path shared with the receive thread
  std::condition_variable arrived_;              // lockstep: every awaited control is in
  std::unique_ptr<dds::Reader> control_reader_;  // last: destroyed first
};

}  // namespace

ServerExit run_server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options,
                      proto::Results& results) {
  Server server(config, track, options);
  return server.run(results);
}

}  // namespace pitwall
