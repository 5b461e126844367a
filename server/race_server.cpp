// The DDS loop around the server core: waits, takes samples, hands controls
// to the control desk, steps the simulation, publishes; the recorder keeps
// the replay, logs and results; the agent watch says whose agent lives.
#include "server/race_server.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <map>
#include <set>
#include <thread>

#include "common/config.h"
#include "common/dds.h"
#include "common/log.h"
#include "common/track_info.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"
#include "server/agent_watch.h"
#include "server/control_desk.h"
#include "server/plan_check.h"
#include "server/race_sim.h"
#include "server/recorder.h"

namespace pitwall {
namespace {

using clock = std::chrono::steady_clock;

double seconds_since(clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); }

// Plans the server takes: within the race's horizon (server/plan_check.h),
// at most this many held per kart, and in force at most this many planner
// periods ahead.
constexpr size_t kMaxPendingPlans = 8;
constexpr uint64_t kMaxPlanPeriodsAhead = 10;
// Lockstep: how often the wait for controls looks at the agents' liveness,
// and after how long it publishes the awaited state again (for an agent that
// lost it, e.g. stopped and rediscovered).
constexpr auto kLivenessPoll = std::chrono::milliseconds(20);
constexpr auto kRepublishAfter = std::chrono::seconds(1);

std::string host_name() {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return host;
}

// Announces and plans refused (controls and claims: the desk counts them).
struct Refused {
  uint64_t malformed_announce = 0, unknown_kart_announce = 0, malformed_plan = 0, unknown_kart_plan = 0;
  uint64_t late_announce = 0, plan_too_long = 0, plan_backlog = 0;
  uint64_t not_owner_plan = 0, plan_beyond_horizon = 0, plan_invalid = 0;
  uint64_t total() const {
    return malformed_announce + unknown_kart_announce + malformed_plan + unknown_kart_plan + late_announce +
           plan_too_long + plan_backlog + not_owner_plan + plan_beyond_horizon + plan_invalid;
  }
};

std::string hex(const dds::Guid& g) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (const uint8_t b : g) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

// The principal (sim::Principal) that sent a sample: who may own a kart.
// Open race: the participant of the sample's writer, by its GUID; a writer
// already unmatched is nobody's. With a keystore, the identity of that
// participant names it instead (the participant's authenticated subject).
sim::Principal principal_of(const dds::Reader& reader, dds_instance_handle_t writer) {
  const auto participant = reader.writer_participant(writer);
  return participant ? hex(*participant) : std::string("(unmatched writer)");
}

// Principals by writer (a writer's participant never changes): one lookup
// per writer, not per sample. At most kMaxWriters remembered (a flood of
// writers costs a lookup each, no memory).
class Principals {
 public:
  // Of `writer`, a writer matched with `reader` (always the same reader).
  const sim::Principal& of(const dds::Reader& reader, dds_instance_handle_t writer) {
    if (auto it = known_.find(writer); it != known_.end()) return it->second;
    scratch_ = principal_of(reader, writer);
    if (known_.size() < kMaxWriters && scratch_[0] != '(') return known_.emplace(writer, scratch_).first->second;
    return scratch_;
  }

 private:
  static constexpr size_t kMaxWriters = 1024;
  std::map<dds_instance_handle_t, sim::Principal> known_;
  sim::Principal scratch_;
};

// The envelope keys the server reads (dds::KeyFilter): the race's karts,
// and on the control topic as many other keys as get a CONTROL_REJECTED
// notice (ControlDesk::refuse_unknown_key).
dds::Keys race_keys(const proto::RaceConfig& config, size_t others = 0) {
  dds::Keys keys{{}, others};
  for (const auto& k : config.karts()) keys.keys.push_back(k.id());
  return keys;
}

class Server {
 public:
  Server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options)
      : config_(config),
        track_(track),
        lockstep_(config.mode() == proto::MODE_LOCKSTEP),
        sim_(track, config),
        desk_(config_),
        watch_(static_cast<size_t>(config.karts_size()), host_name()),
        recorder_(config_, track, options),
        participant_(config.transport().domain(), config.transport().cyclone_config(),
                     dds::race_identity(config, dds::kServerIdentity)),
        state_writer_(participant_, dds::Topic::State, lockstep_),
        results_writer_(participant_, dds::Topic::Results),
        track_writer_(participant_, dds::Topic::Track),
        events_writer_(participant_, dds::Topic::Events),
        announce_reader_(participant_, dds::Topic::Announce, false, race_keys(config)),
        plan_reader_(participant_, dds::Topic::Plan, false, race_keys(config)),
        waitset_(participant_) {
    waitset_.attach(announce_reader_);
    waitset_.attach(plan_reader_);
    // Controls are handled on the DDS receive thread as they arrive (one
    // wake-up less per control); everything they touch is under mutex_,
    // taken per sample so that a flood never holds the tick back.
    control_reader_ = std::make_unique<dds::Reader>(
        participant_, dds::Topic::Control,
        [this](dds::Reader& r) {
          r.take([&](const dds::Sample& s) {
            std::lock_guard lock(mutex_);
            handle_control(r, s);
            if (lockstep_ && desk_.all_arrived()) arrived_.notify_one();
          });
        },
        [this](dds::Reader& r, dds_instance_handle_t w, bool alive) {
          watch_.writer(w, r.writer_participant(w), alive, clock::now());
          arrived_.notify_one();  // the wait for controls looks at the liveness again
        },
        race_keys(config, sim::RejectNotices::kMaxKeys));
  }

  ServerExit run(proto::Results& results) {
    const auto wall_start = clock::now();
    if (participant_.identity().secured())
      spdlog::info("security: {}", dds::security_summary(config_));
    else
      spdlog::warn("security: {}", dds::security_summary(config_));
    publish_track();
    if (!join()) {
      publish_waiting();  // the agents that joined learn whom to trust, then that the race is over
      results = sim_.results();
      results.set_completed(false);
      results.set_error(join_error_);
      finish(results, wall_start);
      return kServerNeverStarted;
    }
    running_ = true;
    announces_refused_before_start_ = announce_reader_.refused_keys();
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
    // Early samples are lost unless every agent's state reader is matched;
    // the server awaits only live control writers. Other readers (viewers)
    // do not count. A kart whose owner has neither is no agent's, and a
    // kart claimed by two participants may be driven by the wrong one: the
    // race does not start with either.
    const double left = config_.timing().join_timeout_s() - seconds_since(start);
    const bool matched = wait_agents_matched(std::chrono::duration<double>(std::max(5.0, left)));
    if (!contested_.empty())
      join_error_ = "race never started: " + contested_ +
                    "; an open race cannot tell which claimant is the kart's agent (docs/security.md)";
    else if (!matched)
      join_error_ = "race never started: karts " + karts_without_agents() +
                    " were announced by participants without a live control writer and a state reader";
    if (!join_error_.empty()) {
      spdlog::error("{}", join_error_);
      return false;
    }
    publish_waiting();
    return true;
  }

  bool agents_matched() const {
    if (!watch_.all_writers_live()) return false;
    const auto readers = state_writer_.matched_participants();
    for (size_t i = 0; i < static_cast<size_t>(sim_.num_karts()); ++i)
      if (std::find(readers.begin(), readers.end(), watch_.participant(i)) == readers.end()) return false;
    return true;
  }

  bool wait_agents_matched(std::chrono::duration<double> timeout) {
    const auto deadline = clock::now() + std::chrono::duration_cast<clock::duration>(timeout);
    while (clock::now() < deadline && contested_.empty()) {
      if (agents_matched()) return true;
      take_announces();  // a rival claim stops the start
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

  std::string karts_without_agents() const {
    const auto readers = state_writer_.matched_participants();
    const auto live = watch_.live_writers();
    std::string out;
    for (size_t i = 0; i < static_cast<size_t>(sim_.num_karts()); ++i) {
      const bool reader = std::find(readers.begin(), readers.end(), watch_.participant(i)) != readers.end();
      if (reader && live[i]) continue;
      out += (out.empty() ? "" : ", ") + std::to_string(config_.karts(static_cast<int>(i)).id());
    }
    return out;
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
      const auto from = principal_of(announce_reader_, s.writer);
      sim::Claim claim;
      {
        std::lock_guard lock(mutex_);
        claim = desk_.claim(a.kart(), from);
      }
      if (claim == sim::Claim::Owned || claim == sim::Claim::SecondKart) {
        refuse_claim(a.kart(), from, fmt::format("{} on {} (pid {})", a.controller(), a.host(), a.pid()), claim);
        return;
      }
      if (a.team() != config_.karts(i).team())
        spdlog::warn("kart {} announces team {} but the config says {}", a.kart(), a.team(), config_.karts(i).team());
      if (joined_.insert(a.kart()).second) {
        spdlog::info("kart {} joined: {} on {} (pid {}, participant {})", a.kart(), a.controller(), a.host(), a.pid(),
                     from);
        watch_agent(static_cast<size_t>(i), s.writer, a);
      }
    });
  }

  // Kart `kart`'s claim from `from` refused (another participant owns it,
  // or `from` owns another kart): logged, counted (the desk), raised as
  // CLAIM_REFUSED (rate-limited per kart). Before the start, a kart claimed
  // by two participants stops the race from starting (join).
  void refuse_claim(uint32_t kart, const sim::Principal& from, const std::string& who, sim::Claim claim) {
    std::optional<proto::Event> notice;
    std::string owner;
    {
      std::lock_guard lock(mutex_);
      owner = desk_.owner(kart).value_or("");
      const std::string reason =
          claim == sim::Claim::SecondKart
              ? fmt::format("claim of kart {} from participant {} ({}) refused: it owns another kart", kart, from, who)
              : fmt::format("claim of kart {} from participant {} ({}) refused: participant {} owns it", kart, from,
                            who, owner);
      if (bad_log_.allow()) spdlog::warn("{}", reason);
      notice = claim_notices_.refuse(kart, reason, clock::now(), sim_.tick(), sim_.time());
    }
    const std::string tag = "kart " + std::to_string(kart) + " ";
    if (!running_ && claim == sim::Claim::Owned && contested_.find(tag) == std::string::npos)
      contested_ +=
          fmt::format("{}{}claimed by participant {} and then by {}", contested_.empty() ? "" : "; ", tag, owner, from);
    send_claim_notice(notice);
  }

  void send_claim_notice(std::optional<proto::Event> notice) {
    if (!notice) return;
    notice->set_kind(proto::Event::CLAIM_REFUSED);
    events_writer_.write(notice->kart(), *notice);
  }

  // Its participant, host and pid, and the control writers it has already.
  void watch_agent(size_t kart, dds_instance_handle_t announcer, const proto::Announce& a) {
    const auto participant = announce_reader_.writer_participant(announcer);
    if (!participant) return;
    watch_.joined(kart, *participant, a.host(), a.pid());
    for (auto w : control_reader_->matched_writers())
      watch_.writer(w, control_reader_->writer_participant(w), true, clock::now());
  }

  // After the start announces are taken and dropped (they cost no memory);
  // those on keys that are no kart are counted, and claims of a kart from
  // a participant that does not own it refused (refuse_claim). A kart's
  // agent announcing again (it saw a waiting state that did not list it
  // yet) is not counted: the count is in the replay, and that re-announce
  // depends on timing.
  void drop_announces() {
    announce_reader_.take([&](const dds::Sample& s) {
      if (!desk_.known_key(s.kart)) {
        ++refused_.late_announce;
        return;
      }
      const auto from = principal_of(announce_reader_, s.writer);
      sim::Claim claim;
      {
        std::lock_guard lock(mutex_);
        claim = desk_.claim(s.kart, from);
      }
      if (claim == sim::Claim::Owned || claim == sim::Claim::SecondKart)
        refuse_claim(s.kart, from, "after the start", claim);
    });
  }

  // The agents' liveness into the desk. mutex_ held.
  void check_liveness() {
    const auto alive = watch_.alive();
    for (size_t i = 0; i < alive.size(); ++i) desk_.set_alive(i, alive[i]);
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
  void handle_control(const dds::Reader& r, const dds::Sample& s) {
    const auto now = clock::now();
    if (!desk_.known_key(s.kart)) {  // not parsed: a flood of random keys costs a count
      const auto offer = desk_.refuse_unknown_key(s.kart, now, tick_now_.load());
      if (offer.notice) events_writer_.write(offer.notice->kart(), *offer.notice);
      return;
    }
    const auto& from = control_principals_.of(r, s.writer);
    if (!desk_.owns(s.kart, from)) {  // not parsed: another participant's controls cost a count
      const auto offer = desk_.refuse_not_owner(s.kart, from, now, tick_now_.load());
      if (offer.notice) events_writer_.write(offer.notice->kart(), *offer.notice);
      return;
    }
    proto::Control c;
    const bool parsed = s.parse(c);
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
      if (!desk_.known_key(s.kart)) {  // not parsed
        ++refused_.unknown_kart_plan;
        if (bad_log_.allow()) spdlog::warn("rejected plan from kart {} which is not in the race", s.kart);
        return;
      }
      const auto& from = plan_principals_.of(plan_reader_, s.writer);
      bool owner;
      {
        std::lock_guard lock(mutex_);
        owner = desk_.owns(s.kart, from);
      }
      if (!owner) {  // not parsed
        ++refused_.not_owner_plan;
        if (bad_log_.allow())
          spdlog::warn("rejected plan for kart {} from participant {}, which does not own it", s.kart, from);
        return;
      }
      proto::Plan p;
      if (!s.parse(p) || p.kart() != s.kart) {
        ++refused_.malformed_plan;
        if (bad_log_.allow()) spdlog::warn("rejected malformed plan (key {})", s.kart);
        return;
      }
      if (plan_refused(p)) return;
      recorder_.plan(std::move(p));
    });
  }

  // Out of bounds (server/plan_check.h), too far ahead, or one too many
  // held for its kart: counted.
  bool plan_refused(const proto::Plan& p) {
    const auto problem = sim::check_plan(p, config_, track_);
    if (problem != sim::PlanProblem::None) {
      ++(problem == sim::PlanProblem::TooLong         ? refused_.plan_too_long
         : problem == sim::PlanProblem::BeyondHorizon ? refused_.plan_beyond_horizon
                                                      : refused_.plan_invalid);
      if (bad_log_.allow())
        spdlog::warn("rejected plan of kart {}: {} ({} waypoints)", p.kart(), sim::describe(problem),
                     p.waypoints_size());
      return true;
    }
    const uint64_t period =
        static_cast<uint64_t>(std::max(1.0, std::round(config_.timing().physics_hz() / config_.timing().planner_hz())));
    const bool far = p.effective_tick() > sim_.tick() + kMaxPlanPeriodsAhead * period;
    if (far || recorder_.pending_plans(p.kart()) >= kMaxPendingPlans) {
      ++refused_.plan_backlog;
      if (bad_log_.allow())
        spdlog::warn("rejected plan of kart {} in force at tick {}: {}", p.kart(), p.effective_tick(),
                     far ? "too far ahead" : "too many held");
      return true;
    }
    return false;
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
    log_refused_keys();
  }

  // Samples the readers' key filters dropped (keys that are no kart): a
  // line a second of race time while they come.
  void log_refused_keys() {
    if (sim_.tick() % static_cast<uint64_t>(config_.timing().physics_hz()) != 0) return;
    const uint64_t now = refused_keys();
    if (now > logged_refused_keys_)
      spdlog::warn("refused {} samples on keys that are no kart in the last second ({} in all)",
                   now - logged_refused_keys_, now);
    logged_refused_keys_ = now;
  }

  uint64_t refused_keys() const {
    return control_reader_->refused_keys() + plan_reader_.refused_keys() + announce_reader_.refused_keys();
  }

  // Lockstep: every awaited control, for as long as its agent lives, at
  // most the guard for hung agents (timing.control_timeout_s).
  void await_controls(const proto::WorldState& w) {
    const auto start = clock::now();
    const auto guard = start + std::chrono::duration_cast<clock::duration>(
                                   std::chrono::duration<double>(config_.timing().control_timeout_s()));
    auto republish = start + kRepublishAfter;
    std::unique_lock lock(mutex_);
    while (!desk_.all_arrived() && clock::now() < guard) {
      arrived_.wait_until(lock, std::min(guard, clock::now() + kLivenessPoll), [&] { return desk_.all_arrived(); });
      check_liveness();
      if (!desk_.all_arrived() && clock::now() >= republish) {
        lock.unlock();
        state_writer_.write(0, w);  // the same state again: an agent that lost it answers it
        lock.lock();
        republish = clock::now() + kRepublishAfter;
      }
    }
    act(desk_.close_tick());
  }

  proto::WorldState state_now() {
    proto::WorldState w;
    sim_.fill_state(w);
    w.mutable_events()->Swap(&unsent_events_);
    unsent_events_.Clear();
    return w;
  }

  void publish_state() {
    const auto w = state_now();
    publish_state(w);
  }

  void publish_state(const proto::WorldState& w) {
    {
      std::lock_guard lock(mutex_);
      recorder_.published(sim_.tick(), clock::now());
      for (const auto& e : desk_.due_notices(clock::now())) events_writer_.write(e.kart(), e);
      for (auto& e : claim_notices_.due(clock::now())) send_claim_notice(std::move(e));
    }
    state_writer_.write(0, w);
  }

  void run_lockstep() {
    const int per_state = ticks_per_state(config_);
    const uint64_t lag = static_cast<uint64_t>(per_state) * 5;
    while (!sim_.over()) {
      const uint64_t tick = sim_.tick();
      {
        std::lock_guard lock(mutex_);
        check_liveness();
        desk_.update_racing(tick, racing());
        desk_.open_tick(tick);
      }
      proto::WorldState w = state_now();
      publish_state(w);
      await_controls(w);
      drop_announces();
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
      drop_announces();
      take_plans();
      std::this_thread::sleep_until(start + dt * static_cast<long>(n));
      {
        std::lock_guard lock(mutex_);
        check_liveness();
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
    const uint64_t foreign_controls = control_reader_->foreign();
    const uint64_t refused_keys_total = refused_keys();
    const uint64_t unknown_controls = control_reader_->refused_keys();
    control_reader_.reset();  // no more callbacks
    for (const auto& e : desk_.drain_notices()) events_writer_.write(e.kart(), e);
    for (auto& e : claim_notices_.drain()) send_claim_notice(std::move(e));
    fill_rejections(results, unknown_controls);
    if (config_.has_name()) results.set_race(config_.name());
    take_plans();
    desk_.end(sim_.tick());
    recorder_.flush_plans(UINT64_MAX, desk_.karts());
    recorder_.close(results, seconds_since(wall_start));
    set_security(results, foreign_controls);  // after the replay's record: these depend on who else is there
    publish_final(results);
    recorder_.write_results_json(results);
    wait_for_acks();
    spdlog::info("race {} after {:.1f} s race time, {:.2f} s wall time; {} bad messages rejected",
                 results.completed() ? "finished" : "stopped", results.race_time(), results.wall_time(),
                 desk_.refused() + refused_.total() + refused_keys_total);
  }

  // `unknown_controls`: those the control reader's key filter refused.
  void fill_rejections(proto::Results& results, uint64_t unknown_controls) const {
    auto* rej = results.mutable_rejected();
    desk_.fill(*rej);
    rej->set_unknown_kart(rej->unknown_kart() + unknown_controls);
    const uint64_t announces = announce_reader_.refused_keys();
    const uint64_t before = running_ ? announces_refused_before_start_ : announces;
    rej->set_malformed_announce(refused_.malformed_announce);
    rej->set_unknown_kart_announce(refused_.unknown_kart_announce + before);
    rej->set_malformed_plan(refused_.malformed_plan);
    rej->set_unknown_kart_plan(refused_.unknown_kart_plan + plan_reader_.refused_keys());
    rej->set_late_announce(refused_.late_announce + announces - before);
    rej->set_plan_too_long(refused_.plan_too_long);
    rej->set_plan_backlog(refused_.plan_backlog);
    rej->set_not_owner_plan(refused_.not_owner_plan);
    rej->set_plan_beyond_horizon(refused_.plan_beyond_horizon);
    rej->set_plan_invalid(refused_.plan_invalid);
    for (auto& kr : *results.mutable_karts()) {
      const int i = kart_index(config_, kr.kart());
      if (i < 0) continue;
      const auto& k = desk_.karts()[static_cast<size_t>(i)];
      kr.set_late_controls(static_cast<uint32_t>(k.late));
      kr.set_agent_lost(static_cast<uint32_t>(k.lost));
    }
  }

  void set_security(proto::Results& results, uint64_t foreign_controls) const {
    results.set_security(dds::security_summary(config_));
    auto* rej = results.mutable_rejected();
    rej->set_foreign_control(foreign_controls);
    rej->set_foreign_plan(plan_reader_.foreign());
    rej->set_foreign_announce(announce_reader_.foreign());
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
  sim::AgentWatch watch_;   // thread-safe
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
  std::string contested_;             // before the start: karts claimed by two participants
  bool running_ = false;              // the race started
  uint64_t announces_refused_before_start_ = 0;  // by announce_reader_'s key filter
  uint64_t logged_refused_keys_ = 0;
  sim::RejectNotices claim_notices_;  // CLAIM_REFUSED, rate-limited per kart (mutex_)
  Principals plan_principals_;
  Refused refused_;
  RateLimit bad_log_{10, 10000};  // a flood logs a line per 10,000
  google::protobuf::RepeatedPtrField<proto::Event> unsent_events_;
  std::atomic<uint64_t> tick_now_{0};            // the sim's tick, for events raised on the receive thread
  std::mutex mutex_;                             // guards the control path shared with the receive thread
  std::condition_variable arrived_;              // lockstep: every awaited control is in
  Principals control_principals_;                // of control_reader_'s writers (mutex_)
  std::unique_ptr<dds::Reader> control_reader_;  // last: destroyed first
};

}  // namespace

ServerExit run_server(const proto::RaceConfig& config, const Track& track, const ServerOptions& options,
                      proto::Results& results) {
  Server server(config, track, options);
  return server.run(results);
}

}  // namespace pitwall
