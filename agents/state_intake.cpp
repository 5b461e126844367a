#include "agents/state_intake.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "common/config.h"
#include "common/enum_names.h"

namespace pitwall {

const char* describe(StateProblem p) {
  return enum_name<kLastStateProblem>(p, {"ok", "untrusted", "malformed", "karts", "non-finite", "out-of-range",
                                          "tick-beyond-race", "tick-backwards", "tick-jump"});
}

StateBounds StateBounds::of(const proto::RaceConfig& config, const Track& track) {
  StateBounds b;
  for (const auto& k : config.karts()) {
    b.ids.push_back(k.id());
    b.teams.push_back(k.team());
  }
  b.checkpoints = static_cast<uint32_t>(track.num_checkpoints());
  b.lanes = static_cast<uint32_t>(track.num_lanes());
  b.laps = config.laps();
  b.length = track.length();
  b.dt = physics_dt(config);
  b.per_state = static_cast<uint64_t>(ticks_per_state(config));
  b.max_tick = static_cast<uint64_t>(std::ceil(config.time_limit_s() / b.dt)) + b.per_state;
  return b;
}

namespace {

bool finite_kart(const proto::KartState& k) {
  for (const double v : {k.x(), k.y(), k.heading(), k.speed(), k.lateral_speed(), k.yaw_rate(), k.wear(),
                         k.lateral_limit(), k.s(), k.offset(), k.finish_time(), k.throttle(), k.steer()})
    if (!std::isfinite(v)) return false;
  for (const double t : k.checkpoint_times())
    if (!std::isfinite(t)) return false;
  return true;
}

bool kart_in_range(const proto::KartState& k, const StateBounds& b) {
  const uint64_t passages = (static_cast<uint64_t>(b.laps) + 1) * b.checkpoints;
  return k.checkpoint() < b.checkpoints && k.lane() < b.lanes && k.lap() <= b.laps && k.passed() <= passages &&
         k.s() >= 0.0 && k.s() <= b.length && static_cast<uint32_t>(k.checkpoint_times_size()) == b.checkpoints;
}

}  // namespace

StateProblem check_state(const proto::WorldState& s, const StateBounds& b) {
  if (static_cast<size_t>(s.karts_size()) != b.ids.size()) return StateProblem::Karts;
  if (!std::isfinite(s.time())) return StateProblem::NonFinite;
  if (s.tick() > b.max_tick || std::abs(s.time() - static_cast<double>(s.tick()) * b.dt) > 0.5 * b.dt)
    return StateProblem::TickBeyondRace;
  for (int i = 0; i < s.karts_size(); ++i) {
    const auto& k = s.karts(i);
    if (k.kart() != b.ids[static_cast<size_t>(i)] || k.team() != b.teams[static_cast<size_t>(i)])
      return StateProblem::Karts;
    if (!finite_kart(k)) return StateProblem::NonFinite;
    if (!kart_in_range(k, b)) return StateProblem::OutOfRange;
  }
  return StateProblem::None;
}

StateIntake::StateIntake(const proto::RaceConfig& config, const Track& track, int kart_index, Drive drive)
    : bounds_(StateBounds::of(config, track)),
      index_(kart_index),
      kart_id_(config.karts(kart_index).id()),
      drive_(std::move(drive)) {
  control_.set_kart(kart_id_);
}

bool StateIntake::listed(const proto::WorldState& s) const {
  for (auto id : s.joined())
    if (id == kart_id_) return true;
  return false;
}

bool StateIntake::answers_announce(const proto::WorldState& s) const {
  if (check_state(s, bounds_) != StateProblem::None) return false;
  return s.phase() == proto::PHASE_RUNNING || (s.phase() == proto::PHASE_WAITING && listed(s));
}

StateProblem StateIntake::check_tick(const proto::WorldState& s, time_point now) const {
  if (last_tick_ < 0) return StateProblem::None;
  const auto last = static_cast<uint64_t>(last_tick_);
  if (s.tick() < last) return StateProblem::TickBackwards;
  const double elapsed = std::chrono::duration<double>(now - last_time_).count();
  const double allowed = static_cast<double>(bounds_.per_state) + std::max(0.0, elapsed) / bounds_.dt * kMaxSpeedup;
  return static_cast<double>(s.tick() - last) > allowed ? StateProblem::TickJump : StateProblem::None;
}

StateIntake::Step StateIntake::take(Sender sender, bool parsed, const proto::WorldState& s, time_point now) {
  if (!parsed) return refuse(StateProblem::Malformed, s);
  // Before a server is trusted, a waiting state that does not list the
  // kart (the server may have missed its announce) asks for an announce.
  if (sender == Sender::Unknown && s.phase() == proto::PHASE_WAITING && !listed(s)) return Step::Announce;
  if (sender != Sender::Server) return refuse(StateProblem::Untrusted, s);
  if (const auto p = check_state(s, bounds_); p != StateProblem::None) return refuse(p, s);
  if (s.phase() == proto::PHASE_WAITING) return listed(s) ? Step::Ignored : Step::Announce;
  if (const auto p = check_tick(s, now); p != StateProblem::None) return refuse(p, s);
  if (s.phase() == proto::PHASE_FINISHED) return Step::Finished;
  const auto tick = static_cast<int64_t>(s.tick());
  if (tick == last_tick_) return answered_ > 0 && control_.tick() == s.tick() ? Step::Repeat : Step::Ignored;
  last_tick_ = tick;
  last_time_ = now;
  const auto& me = s.karts(index_);
  if (me.finished() || me.dnf()) return Step::Ignored;
  const Controls cmd = drive_(s);
  control_.set_tick(s.tick());
  control_.set_throttle(cmd.throttle);
  control_.set_steer(cmd.steer);
  ++answered_;
  return Step::Answered;
}

StateIntake::Step StateIntake::refuse(StateProblem p, const proto::WorldState& s) {
  ++refused_[static_cast<size_t>(p)];
  if (log_.allow())
    spdlog::warn("kart {}: refused a state ({}; tick {}, phase {}); {} refused so far", kart_id_, describe(p), s.tick(),
                 static_cast<int>(s.phase()), refused_total());
  return Step::Refused;
}

uint64_t StateIntake::refused_total() const {
  uint64_t n = 0;
  for (const auto c : refused_) n += c;
  return n;
}

std::string StateIntake::refusals_text() const {
  std::string out;
  for (int i = 1; i < kNumStateProblems; ++i) {
    const uint64_t n = refused_[static_cast<size_t>(i)];
    if (n > 0) out += fmt::format("{}{} {}", out.empty() ? "" : ", ", describe(static_cast<StateProblem>(i)), n);
  }
  return out;
}

}  // namespace pitwall
