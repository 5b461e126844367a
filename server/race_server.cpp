#include "server/race_server.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "common/config.h"
#include "common/dds.h"
#include "common/log.h"
#include "common/replay.h"
#include "common/textproto.h"
#include "common/track_info.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"
#include "server/control_check.h"
#include "server/race_sim.h"
#include "server/reject_notices.h"

namespace pitwall {
namespace {

using clock = std::chrono::steady_clock;

double seconds_since(clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); }

void write_results_json(const std::string& path, const proto::Results& results) {
  std::string json;
  google::protobuf::util::JsonPrintOptions opts;
  opts.add_whitespace = true;
  opts.always_print_primitive_fields = true;
  opts.preserve_proto_field_names = true;
  if (!google::protobuf::util::MessageToJsonString(results, &json, opts).ok())
    throw std::runtime_error("cannot encode results");
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << json;
    if (!out) throw std::runtime_error(tmp + ": cannot write");
  }
  std::filesystem::rename(tmp, path);  // atomic: readers see all or nothing
}

class Server {
 public:
  Server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options)
      : config_(config),
        track_(track),
        options_(options),
        lockstep_(config.mode() == proto::MODE_LOCKSTEP),
        sim_(track, config),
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
    const size_t n = static_cast<size_t>(sim_.num_karts());
    pending_.assign(n, std::nullopt);
    last_control_time_.assign(n, clock::now());
    last_control_tick_.assign(n, -1);
    late_.assign(n, 0);
    awaiting_.assign(n, 0);
    racing_.assign(n, 0);
    stop_tick_.assign(n, UINT64_MAX);
    silent_.assign(n, 0);
    if (options_.write_replay) {
      std::filesystem::create_directories(options_.out_dir);
      replay_ = std::make_unique<ReplayWriter>(options_.out_dir + "/race.replay");
      proto::ReplayRecord rec;
      auto* h = rec.mutable_header();
      h->set_format("pitwall-replay-1");
      h->set_config_text(to_text(config_));
      h->set_track_text(to_text(track_.spec()));
      replay_->write(rec);
    }
    // Controls are handled on the DDS receive thread as they arrive (one
    // wake-up less per control); everything they touch is under mutex_.
    control_reader_ = std::make_unique<dds::Reader>(participant_, dds::Topic::Control, false, [this](dds::Reader& r) {
      std::lock_guard lock(mutex_);
      r.take([&](const dds::Sample& s) { handle_control(s); });
      if (lockstep_ && all_arrived()) arrived_.notify_one();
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
        std::string missing;
        for (const auto& k : config_.karts())
          if (!joined_.count(k.id())) missing += (missing.empty() ? "" : ", ") + std::to_string(k.id());
        join_error_ = "race never started: karts " + missing + " did not join within " +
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

  void take_announces() {
    announce_reader_.take([&](const dds::Sample& s) {
      proto::Announce a;
      if (!s.parse(a) || a.kart() != s.kart) {
        ++rejected_.malformed_announce;
        if (bad_log_.allow()) spdlog::warn("malformed announce (key {})", s.kart);
        return;
      }
      const int i = kart_index(config_, a.kart());
      if (i < 0) {
        ++rejected_.unknown_kart_announce;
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

  // ---- controls ----------------------------------------------------------
  struct Rejections {
    uint64_t malformed = 0, non_finite = 0, out_of_range = 0, unknown_kart = 0, stale = 0;
    uint64_t malformed_announce = 0, unknown_kart_announce = 0, malformed_plan = 0, unknown_kart_plan = 0;
  };

  // Tells the client claiming `key` that its control was refused (rate-limited
  // per key, reasons/counts in the event). mutex_ held.
  void notify_rejected(uint32_t key, const std::string& reason) {
    const uint64_t tick = tick_now_.load();
    const auto e = notices_.refuse(key, reason, clock::now(), tick, static_cast<double>(tick) * physics_dt(config_));
    if (e) events_writer_.write(e->kart(), *e);
  }

  // Held-back rejection notices whose interval elapsed. mutex_ held.
  void send_due_notices() {
    for (const auto& e : notices_.due(clock::now())) events_writer_.write(e.kart(), e);
  }

  // Validates one control sample; on success stores it as pending. Runs on
  // the receive thread with mutex_ held.
  void handle_control(const dds::Sample& s) {
    proto::Control c;
    const bool parsed = s.parse(c);
    const auto problem = sim::check_control(parsed, c, s.kart, config_);
    if (problem != sim::ControlProblem::None) {
      switch (problem) {
        case sim::ControlProblem::Malformed:
          ++rejected_.malformed;
          break;
        case sim::ControlProblem::UnknownKart:
          ++rejected_.unknown_kart;
          break;
        case sim::ControlProblem::NonFinite:
          ++rejected_.non_finite;
          break;
        default:
          ++rejected_.out_of_range;
          break;
      }
      const std::string reason = fmt::format("{} control (kart {}, tick {}, throttle {}, steer {})",
                                             sim::describe(problem), c.kart(), c.tick(), c.throttle(), c.steer());
      if (bad_log_.allow()) spdlog::warn("rejected {} (key {}, {} bytes)", reason, s.kart, s.size);
      notify_rejected(s.kart, reason);
      return;
    }
    const size_t k = static_cast<size_t>(kart_index(config_, c.kart()));
    if (!racing_[k]) return;  // before the start, or finished: nothing to control
    const bool wrong_tick =
        !accepting_ || (lockstep_ ? c.tick() != awaited_tick_ : static_cast<int64_t>(c.tick()) < last_control_tick_[k]);
    if (wrong_tick) {
      ++rejected_.stale;
      const std::string reason =
          lockstep_ ? fmt::format("stale control for tick {} (awaiting tick {})", c.tick(), awaited_tick_)
                    : fmt::format("stale control for tick {} (already had tick {})", c.tick(), last_control_tick_[k]);
      if (bad_log_.allow()) spdlog::warn("ignored control from kart {}: {}", c.kart(), reason);
      notify_rejected(s.kart, reason);
      return;
    }
    if (static_cast<int64_t>(c.tick()) > last_control_tick_[k]) record_latency(c.tick());
    last_control_tick_[k] = static_cast<int64_t>(c.tick());
    last_control_time_[k] = clock::now();
    pending_[k] = c;
    if (silent_[k]) {
      silent_[k] = 0;  // it is back; awaited again from the next tick
      spdlog::info("kart {}: controls are back", c.kart());
    }
  }

  void record_latency(uint64_t tick) {
    auto it = publish_time_.find(tick);
    if (it != publish_time_.end())
      latency_us_.push_back(
          static_cast<float>(std::chrono::duration<double, std::micro>(clock::now() - it->second).count()));
  }

  bool all_arrived() const {
    for (size_t k = 0; k < pending_.size(); ++k)
      if (awaiting_[k] && !pending_[k]) return false;
    return true;
  }

  // Which karts are racing and which controls are awaited (racing and not
  // silent); snapshots for the receive thread, mutex_ held.
  void update_awaiting() {
    for (size_t k = 0; k < awaiting_.size(); ++k) {
      if (racing_[k] && !racing(k)) stop_tick_[k] = sim_.tick();
      racing_[k] = racing(k) ? 1 : 0;
      awaiting_[k] = racing_[k] && !silent_[k];
    }
  }

  // A kart whose controls stopped: brake gently, wheels straight, until they
  // return (it is no longer waited for in lockstep). mutex_ held.
  void fall_silent(size_t k, const char* why) {
    ++late_[k];
    silent_[k] = 1;
    if (late_log_.allow())
      spdlog::warn("kart {}: {}; slowing it down until its controls return", config_.karts(static_cast<int>(k)).id(),
                   why);
    slow_down(k);
  }

  // The control of a silent kart, every tick: brake at half force towards a
  // standstill (never into reverse), wheels straight.
  void slow_down(size_t k) {
    const double v = sim_.physics().state(static_cast<int>(k)).speed;
    proto::Control safe;
    safe.set_kart(config_.karts(static_cast<int>(k)).id());
    safe.set_tick(sim_.tick());
    safe.set_throttle(v > 0.2 ? -0.5 : (v < -0.2 ? 0.5 : 0.0));
    const auto& now = sim_.control(static_cast<int>(k));
    if (now.throttle != safe.throttle() || now.steer != 0.0) apply(k, safe);
  }

  void apply(size_t k, const proto::Control& c) {
    sim_.set_control(static_cast<int>(k), Controls{c.throttle(), c.steer()});
    if (replay_) {
      proto::ReplayRecord rec;
      *rec.mutable_control() = c;
      replay_->write(rec);
    }
  }

  void take_plans() {
    plan_reader_.take([&](const dds::Sample& s) {
      proto::Plan p;
      if (!s.parse(p) || p.kart() != s.kart) {
        ++rejected_.malformed_plan;
        if (bad_log_.allow()) spdlog::warn("rejected malformed plan (key {})", s.kart);
        return;
      }
      if (kart_index(config_, p.kart()) < 0) {
        ++rejected_.unknown_kart_plan;
        if (bad_log_.allow()) spdlog::warn("rejected plan from kart {} which is not in the race", p.kart());
        return;
      }
      pending_plans_.emplace(std::make_pair(p.effective_tick(), p.kart()), std::move(p));
    });
  }

  // Plans go into the replay in (effective tick, kart) order once they are
  // `lag` ticks old, so the replay does not depend on arrival timing. A plan
  // that would come into force after its kart stopped racing (finished, or
  // the race ended while it was being made) was never in force: dropped.
  void flush_plans(uint64_t upto) {
    while (!pending_plans_.empty() && pending_plans_.begin()->first.first <= upto) {
      const auto& [effective, kart] = pending_plans_.begin()->first;
      const int i = kart_index(config_, kart);
      if (replay_ && effective < stop_tick_[static_cast<size_t>(i)]) {
        proto::ReplayRecord rec;
        *rec.mutable_plan() = pending_plans_.begin()->second;
        replay_->write(rec);
      }
      pending_plans_.erase(pending_plans_.begin());
    }
  }

  // ---- stepping ----------------------------------------------------------
  bool racing(size_t k) const {
    const auto& r = sim_.referee().kart(static_cast<int>(k));
    return !r.finished && !r.dnf;
  }

  void step_once() {
    const auto& events = sim_.step();
    tick_now_.store(sim_.tick());
    for (const auto& e : events) {
      log_event(e);
      events_writer_.write(e.kart(), e);
      *unsent_events_.Add() = e;
    }
    if (replay_) {
      proto::ReplayRecord rec;
      auto* st = rec.mutable_state();
      sim_.fill_state(*st);
      for (auto& k : *st->mutable_karts()) k.clear_checkpoint_times();  // derivable from the events
      for (const auto& e : events) *st->add_events() = e;
      replay_->write(rec);
    }
    progress_log();
  }

  void publish_state() {
    proto::WorldState w;
    sim_.fill_state(w);
    w.mutable_events()->Swap(&unsent_events_);
    unsent_events_.Clear();
    {
      std::lock_guard lock(mutex_);
      publish_time_[sim_.tick()] = clock::now();
      if (publish_time_.size() > 256) publish_time_.erase(publish_time_.begin());
      send_due_notices();
    }
    state_writer_.write(0, w);
  }

  void run_lockstep() {
    const int per_state = ticks_per_state(config_);
    const auto timeout = std::chrono::duration<double>(config_.timing().control_timeout_s());
    const uint64_t lag = static_cast<uint64_t>(per_state) * 5;
    while (!sim_.over()) {
      {
        std::lock_guard lock(mutex_);
        awaited_tick_ = sim_.tick();
        std::fill(pending_.begin(), pending_.end(), std::nullopt);
        update_awaiting();
        accepting_ = true;
      }
      publish_state();
      const auto deadline = clock::now() + std::chrono::duration_cast<clock::duration>(timeout);
      {
        std::unique_lock lock(mutex_);
        if (!arrived_.wait_until(lock, deadline, [&] { return all_arrived(); })) {
          for (size_t k = 0; k < pending_.size(); ++k)
            if (awaiting_[k] && !pending_[k]) fall_silent(k, "no control within the lockstep timeout");
        }
        for (size_t k = 0; k < pending_.size(); ++k) {
          if (pending_[k])
            apply(k, *pending_[k]);
          else if (silent_[k] && racing(k))
            slow_down(k);
        }
        accepting_ = false;  // late answers for this tick are stale
      }
      take_plans();
      if (awaited_tick_ >= lag) flush_plans(awaited_tick_ - lag);
      for (int t = 0; t < per_state && !sim_.over(); ++t) step_once();
    }
  }

  void run_realtime() {
    const int per_state = ticks_per_state(config_);
    const auto dt = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(physics_dt(config_)));
    const auto stale = std::chrono::duration<double>(config_.timing().stale_control_s());
    const auto start = clock::now();
    {
      std::lock_guard lock(mutex_);
      std::fill(last_control_time_.begin(), last_control_time_.end(), start);
      update_awaiting();
      accepting_ = true;
    }
    publish_state();
    uint64_t n = 0;
    while (!sim_.over()) {
      const auto target = start + dt * static_cast<long>(n + 1);
      take_plans();
      std::this_thread::sleep_until(target);
      std::lock_guard lock(mutex_);
      const auto now = clock::now();
      for (size_t k = 0; k < pending_.size(); ++k) {
        if (!racing(k)) continue;
        if (pending_[k]) {
          apply(k, *pending_[k]);
          pending_[k].reset();
        } else if (silent_[k]) {
          slow_down(k);
        } else if (now - last_control_time_[k] > stale) {
          fall_silent(k, "control stale");
        }
      }
      flush_plans(sim_.tick());
      step_once();
      update_awaiting();
      ++n;
      if (sim_.tick() % static_cast<uint64_t>(per_state) == 0) {
        mutex_.unlock();
        publish_state();
        mutex_.lock();
      }
    }
  }

  // ---- logging and the end -----------------------------------------------
  void log_event(const proto::Event& e) {
    const auto kname = [&](uint32_t id) {
      const int i = kart_index(config_, id);
      return i < 0 ? std::to_string(id) : kart_name(config_.karts(i));
    };
    switch (e.kind()) {
      case proto::Event::COLLISION:
        spdlog::info("t={:.2f} collision: {} at fault against {}", e.time(), kname(e.kart()), kname(e.other()));
        break;
      case proto::Event::ILLEGAL_LANE_CHANGE:
        spdlog::info("t={:.2f} illegal lane change by {} ({} on this straight)", e.time(), kname(e.kart()), e.count());
        break;
      case proto::Event::TRACK_LIMIT:
        spdlog::info("t={:.2f} {} touched a wall", e.time(), kname(e.kart()));
        break;
      case proto::Event::FINISH:
        spdlog::info("t={:.2f} {} finished P{}", e.time(), kname(e.kart()), e.position());
        break;
      case proto::Event::DNF:
        spdlog::info("t={:.2f} {} did not finish", e.time(), kname(e.kart()));
        break;
      case proto::Event::LAP:
        spdlog::debug("t={:.2f} {} completed lap {}", e.time(), kname(e.kart()), e.lap());
        break;
      default:
        spdlog::trace("t={:.2f} event {} kart {}", e.time(), static_cast<int>(e.kind()), e.kart());
        break;
    }
  }

  void progress_log() {
    const uint64_t every = static_cast<uint64_t>(std::lround(10.0 * config_.timing().physics_hz()));
    if (sim_.tick() % every != 0) return;
    int best = 0;
    for (int i = 1; i < sim_.num_karts(); ++i)
      if (sim_.referee().kart(i).progress > sim_.referee().kart(best).progress) best = i;
    const auto& lead = sim_.referee().kart(best);
    spdlog::info("t={:.0f} s: leader {} on lap {}/{}", sim_.time(), kart_name(config_.karts(best)),
                 std::min<int>(lead.lap + 1, static_cast<int>(config_.laps())), config_.laps());
  }

  void finish(proto::Results& results, clock::time_point wall_start) {
    control_reader_.reset();  // no more callbacks
    for (const auto& e : notices_.drain()) events_writer_.write(e.kart(), e);
    auto* rej = results.mutable_rejected();
    rej->set_malformed(rejected_.malformed);
    rej->set_non_finite(rejected_.non_finite);
    rej->set_out_of_range(rejected_.out_of_range);
    rej->set_unknown_kart(rejected_.unknown_kart);
    rej->set_stale(rejected_.stale);
    rej->set_malformed_announce(rejected_.malformed_announce);
    rej->set_unknown_kart_announce(rejected_.unknown_kart_announce);
    rej->set_malformed_plan(rejected_.malformed_plan);
    rej->set_unknown_kart_plan(rejected_.unknown_kart_plan);
    for (auto& kr : *results.mutable_karts()) {
      const int i = kart_index(config_, kr.kart());
      if (i >= 0) kr.set_late_controls(static_cast<uint32_t>(late_[static_cast<size_t>(i)]));
    }
    if (config_.has_name()) results.set_race(config_.name());
    // The replay keeps what is deterministic: no wall time, no latency.
    take_plans();
    for (auto& t : stop_tick_) t = std::min(t, sim_.tick());
    flush_plans(UINT64_MAX);
    if (replay_) {
      proto::ReplayRecord rec;
      *rec.mutable_results() = results;
      replay_->write(rec);
      replay_->flush();
    }
    results.set_wall_time(seconds_since(wall_start));
    if (!latency_us_.empty()) {
      std::sort(latency_us_.begin(), latency_us_.end());
      const auto pct = [&](double q) {
        return latency_us_[std::min(latency_us_.size() - 1,
                                    static_cast<size_t>(q * static_cast<double>(latency_us_.size())))];
      };
      auto* l = results.mutable_control_latency();
      l->set_samples(latency_us_.size());
      l->set_p50_us(pct(0.5));
      l->set_p99_us(pct(0.99));
      l->set_max_us(latency_us_.back());
    }
    // Tell the agents, then the world.
    proto::WorldState w;
    sim_.fill_state(w);
    w.set_phase(proto::PHASE_FINISHED);
    w.mutable_events()->Swap(&unsent_events_);
    for (int i = 0; i < 3; ++i) state_writer_.write(0, w);
    results_writer_.write(0, results);
    std::filesystem::create_directories(options_.out_dir);
    write_results_json(options_.out_dir + "/results.json", results);
    // Give the samples time to leave before the participant goes away: until
    // the agents acknowledged the final state (reliable in lockstep; on a
    // loaded machine 300 ms was sometimes not enough and an agent waited in
    // vain for the end), at least 300 ms (best effort in real time).
    const auto acked_until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
    if (!state_writer_.wait_for_acks(std::chrono::seconds(3)) ||
        !results_writer_.wait_for_acks(std::chrono::seconds(1)) ||
        !events_writer_.wait_for_acks(std::chrono::seconds(1)))
      spdlog::warn("not every agent acknowledged the final state within 3 s");
    std::this_thread::sleep_until(acked_until);
    const uint64_t bad = rejected_.malformed + rejected_.non_finite + rejected_.out_of_range + rejected_.unknown_kart +
                         rejected_.malformed_announce + rejected_.unknown_kart_announce + rejected_.malformed_plan +
                         rejected_.unknown_kart_plan;
    spdlog::info("race {} after {:.1f} s race time, {:.2f} s wall time; {} bad messages rejected",
                 results.completed() ? "finished" : "stopped", results.race_time(), results.wall_time(), bad);
  }

  proto::RaceConfig config_;
  const Track& track_;
  ServerOptions options_;
  bool lockstep_;
  sim::RaceSim sim_;
  dds::Participant participant_;
  dds::Writer state_writer_;
  dds::Writer results_writer_;
  dds::Writer track_writer_;
  dds::Writer events_writer_;  // every referee event and CONTROL_REJECTED, one per sample
  dds::Reader announce_reader_;
  dds::Reader plan_reader_;
  dds::WaitSet waitset_;
  std::unique_ptr<ReplayWriter> replay_;
  std::set<uint32_t> joined_;
  std::string join_error_;
  std::vector<std::optional<proto::Control>> pending_;
  std::vector<clock::time_point> last_control_time_;
  std::vector<int64_t> last_control_tick_;
  std::vector<uint64_t> late_;
  uint64_t awaited_tick_ = 0;
  Rejections rejected_;
  RateLimit bad_log_, late_log_;
  sim::RejectNotices notices_;         // CONTROL_REJECTED per key, rate-limited; mutex_
  std::atomic<uint64_t> tick_now_{0};  // the sim's tick, for events raised on the receive thread
  std::map<uint64_t, clock::time_point> publish_time_;
  std::vector<float> latency_us_;
  std::map<std::pair<uint64_t, uint32_t>, proto::Plan> pending_plans_;
  google::protobuf::RepeatedPtrField<proto::Event> unsent_events_;
  std::mutex mutex_;                             // guards the control path shared with the receive thread
  std::condition_variable arrived_;              // lockstep: every awaited control is in
  std::vector<char> awaiting_;                   // controls awaited this tick (lockstep)
  std::vector<char> racing_;                     // karts still racing
  std::vector<char> silent_;                     // karts whose controls stopped coming
  std::vector<uint64_t> stop_tick_;              // tick at which each kart stopped racing
  bool accepting_ = false;                       // controls are taken now
  std::unique_ptr<dds::Reader> control_reader_;  // last: destroyed first
};

}  // namespace

ServerExit run_server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options,
                      proto::Results& results) {
  Server server(config, track, options);
  return server.run(results);
}

}  // namespace pitwall
