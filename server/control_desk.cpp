#include "server/control_desk.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "common/config.h"
#include "common/enum_names.h"

namespace pitwall::sim {

const char* describe(ControlProblem p) {
  return enum_name<ControlProblem::OutOfRange>(p, {"ok", "malformed", "unknown kart", "non-finite", "out of range"});
}

ControlProblem check_control(bool parsed, const proto::Control& c, uint32_t key, const proto::RaceConfig& config) {
  if (!parsed || c.kart() != key) return ControlProblem::Malformed;
  if (kart_index(config, c.kart()) < 0) return ControlProblem::UnknownKart;
  if (!std::isfinite(c.throttle()) || !std::isfinite(c.steer())) return ControlProblem::NonFinite;
  if (std::abs(c.throttle()) > 1.0 || std::abs(c.steer()) > 1.0) return ControlProblem::OutOfRange;
  return ControlProblem::None;
}

proto::Control slow_down_control(uint32_t kart, uint64_t tick, double speed) {
  proto::Control safe;
  safe.set_kart(kart);
  safe.set_tick(tick);
  safe.set_throttle(speed > 0.2 ? -0.5 : (speed < -0.2 ? 0.5 : 0.0));
  return safe;
}

namespace {

// The field of Results.rejected that counts each verdict of refuse().
using RejectionField = void (proto::Rejections::*)(uint64_t);
const std::array<std::pair<Verdict, RejectionField>, 8> kRejectionFields{{
    {Verdict::Malformed, &proto::Rejections::set_malformed},
    {Verdict::NonFinite, &proto::Rejections::set_non_finite},
    {Verdict::OutOfRange, &proto::Rejections::set_out_of_range},
    {Verdict::UnknownKart, &proto::Rejections::set_unknown_kart},
    {Verdict::Stale, &proto::Rejections::set_stale},
    {Verdict::FutureTick, &proto::Rejections::set_future_tick},
    {Verdict::TooOld, &proto::Rejections::set_too_old},
    {Verdict::NotOwner, &proto::Rejections::set_not_owner},
}};

Verdict verdict_of(ControlProblem p) {
  switch (p) {
    case ControlProblem::None:
      return Verdict::Taken;
    case ControlProblem::Malformed:
      return Verdict::Malformed;
    case ControlProblem::UnknownKart:
      return Verdict::UnknownKart;
    case ControlProblem::NonFinite:
      return Verdict::NonFinite;
    case ControlProblem::OutOfRange:
      return Verdict::OutOfRange;
  }
  return Verdict::Malformed;
}

}  // namespace

ControlDesk::ControlDesk(const proto::RaceConfig& config)
    : config_(config),
      lockstep_(config.mode() == proto::MODE_LOCKSTEP),
      dt_(physics_dt(config)),
      stale_after_(config.timing().stale_control_s()),
      max_age_ticks_(static_cast<uint64_t>(std::llround(config.timing().stale_control_s() / dt_))) {
  slots_.resize(static_cast<size_t>(config.karts_size()));
  for (int i = 0; i < config.karts_size(); ++i) {
    slots_[static_cast<size_t>(i)].id = config.karts(i).id();
    slots_[static_cast<size_t>(i)].external = is_external(config.karts(i));
  }
}

Offer ControlDesk::offer(bool parsed, const proto::Control& c, uint32_t key, time_point now, uint64_t race_tick) {
  const auto problem = check_control(parsed, c, key, config_);
  if (problem != ControlProblem::None)
    return refuse(verdict_of(problem),
                  fmt::format("{} control (kart {}, tick {}, throttle {}, steer {})", describe(problem), c.kart(),
                              c.tick(), c.throttle(), c.steer()),
                  key, now, race_tick);
  KartSlot& k = slots_[static_cast<size_t>(kart_index(config_, c.kart()))];
  if (!k.racing) return Offer{Verdict::NotRacing, "", false, std::nullopt};  // before the start, or finished
  if (lockstep_ && static_cast<int64_t>(c.tick()) == k.last_control_tick)
    return Offer{Verdict::Repeat, "", false, std::nullopt};
  if (auto refused = refuse_tick(k, c, key, now, race_tick)) return *refused;
  Offer offer;
  take(k, c, now, offer);
  return offer;
}

bool ControlDesk::known_key(uint32_t key) const {
  return std::any_of(slots_.begin(), slots_.end(), [&](const KartSlot& k) { return k.id == key; });
}

Offer ControlDesk::refuse_unknown_key(uint32_t key, time_point now, uint64_t race_tick) {
  return refuse(Verdict::UnknownKart, fmt::format("unknown kart control (key {})", key), key, now, race_tick);
}

KartSlot* ControlDesk::slot_of(uint32_t key) {
  for (auto& k : slots_)
    if (k.id == key) return &k;
  return nullptr;
}

const KartSlot* ControlDesk::slot_of(uint32_t key) const {
  for (const auto& k : slots_)
    if (k.id == key) return &k;
  return nullptr;
}

Claim ControlDesk::claim(uint32_t key, const Principal& from) {
  KartSlot* k = slot_of(key);
  if (k == nullptr) return Claim::Owned;  // the caller asks known_key first
  if (!k->owner) {
    const bool second = std::any_of(slots_.begin(), slots_.end(), [&](const KartSlot& o) {
      return &o != k && o.owner == from && !(o.external && k->external);
    });
    if (second) {
      ++claim_second_kart_;
      return Claim::SecondKart;
    }
    k->owner = from;
    return Claim::Taken;
  }
  if (*k->owner == from) return Claim::Again;
  ++claim_taken_;
  return Claim::Owned;
}

void ControlDesk::assign_owner(uint32_t key, Principal who) {
  if (KartSlot* k = slot_of(key)) k->owner = std::move(who);
}

bool ControlDesk::owns(uint32_t key, const Principal& from) const {
  const KartSlot* k = slot_of(key);
  return k != nullptr && k->owner && *k->owner == from;
}

const std::optional<Principal>& ControlDesk::owner(uint32_t key) const {
  static const std::optional<Principal> none;
  const KartSlot* k = slot_of(key);
  return k != nullptr ? k->owner : none;
}

Offer ControlDesk::refuse_not_owner(uint32_t key, const Principal& from, time_point now, uint64_t race_tick) {
  return refuse(Verdict::NotOwner, fmt::format("control for kart {} from {}, which does not own it", key, from), key,
                now, race_tick);
}

// A control for a tick the desk does not take now, refused with its reason.
std::optional<Offer> ControlDesk::refuse_tick(const KartSlot& k, const proto::Control& c, uint32_t key, time_point now,
                                              uint64_t race_tick) {
  if (!lockstep_ && accepting_ && c.tick() > race_tick)
    return refuse(Verdict::FutureTick, fmt::format("control for future tick {} (race at tick {})", c.tick(), race_tick),
                  key, now, race_tick);
  if (!lockstep_ && accepting_ && race_tick - c.tick() > max_age_ticks_)
    return refuse(Verdict::TooOld, fmt::format("control for tick {} too old (race at tick {})", c.tick(), race_tick),
                  key, now, race_tick);
  if (!stale_tick(k, c.tick())) return std::nullopt;
  const std::string reason =
      lockstep_ ? fmt::format("stale control for tick {} (awaiting tick {})", c.tick(), awaited_tick_)
                : fmt::format("stale control for tick {} (already had tick {})", c.tick(), k.last_control_tick);
  return refuse(Verdict::Stale, reason, key, now, race_tick);
}

bool ControlDesk::stale_tick(const KartSlot& k, uint64_t tick) const {
  if (!accepting_) return true;
  return lockstep_ ? tick != awaited_tick_ : static_cast<int64_t>(tick) < k.last_control_tick;
}

void ControlDesk::take(KartSlot& k, const proto::Control& c, time_point now, Offer& offer) {
  offer.new_tick = static_cast<int64_t>(c.tick()) > k.last_control_tick;
  k.last_control_tick = static_cast<int64_t>(c.tick());
  k.last_control_time = now;
  k.pending = c;
  if (k.silent) {
    k.silent = false;  // it is back; awaited again from the next tick
    spdlog::info("kart {}: controls are back", k.id);
  }
}

Offer ControlDesk::refuse(Verdict v, std::string reason, uint32_t key, time_point now, uint64_t race_tick) {
  ++refusals_[v];
  if (bad_log_.allow()) spdlog::warn("rejected {} (key {})", reason, key);
  Offer offer{v, std::move(reason), false, std::nullopt};
  offer.notice = notices_.refuse(key, offer.reason, now, race_tick, static_cast<double>(race_tick) * dt_);
  return offer;
}

void ControlDesk::update_racing(uint64_t tick, const std::vector<bool>& racing) {
  for (size_t i = 0; i < slots_.size(); ++i) {
    KartSlot& k = slots_[i];
    if (k.racing && !racing[i]) k.stop_tick = tick;
    k.racing = racing[i];
    k.awaited = k.racing && k.alive && !k.silent;
  }
}

void ControlDesk::set_alive(size_t kart, bool alive) {
  KartSlot& k = slots_[kart];
  if (k.alive == alive) return;
  k.alive = alive;
  if (!alive) {
    ++k.lost;
    k.silent = true;
    k.awaited = false;
    spdlog::warn("kart {}: its agent is gone; not awaited, slowed down", k.id);
  } else {
    // Lockstep awaits it from the next tick; in real time its next control counts.
    if (lockstep_) k.silent = false;
    spdlog::info("kart {}: its agent is back{}", k.id, lockstep_ ? "; awaited from the next tick" : "");
  }
}

void ControlDesk::open_tick(uint64_t tick) {
  awaited_tick_ = tick;
  for (auto& k : slots_) {
    k.pending.reset();
    k.awaited = k.racing && k.alive && !k.silent;
  }
  accepting_ = true;
}

bool ControlDesk::all_arrived() const {
  for (const auto& k : slots_)
    if (k.awaited && !k.pending) return false;
  return true;
}

std::vector<Action> ControlDesk::close_tick() {
  std::vector<Action> out;
  std::vector<bool> fell(slots_.size(), false);
  for (size_t i = 0; i < slots_.size(); ++i) {
    if (!slots_[i].awaited || slots_[i].pending) continue;
    fall_silent(slots_[i], "no control within timing.control_timeout_s from its live agent");
    fell[i] = true;
    out.push_back(Action{Action::SlowDown, i, {}});
  }
  for (size_t i = 0; i < slots_.size(); ++i) {
    const KartSlot& k = slots_[i];
    if (k.pending)
      out.push_back(Action{Action::Apply, i, *k.pending});
    else if (!k.awaited && k.racing && !fell[i])  // silent, gone, or back and awaited from the next tick
      out.push_back(Action{Action::SlowDown, i, {}});
  }
  accepting_ = false;  // late answers for this tick are stale
  return out;
}

void ControlDesk::end(uint64_t tick) {
  for (auto& k : slots_) k.stop_tick = std::min(k.stop_tick, tick);
}

void ControlDesk::start(time_point now) {
  for (auto& k : slots_) k.last_control_time = now;
  accepting_ = true;
}

std::vector<Action> ControlDesk::due(time_point now) {
  std::vector<Action> out;
  for (size_t i = 0; i < slots_.size(); ++i) {
    KartSlot& k = slots_[i];
    if (!k.racing) continue;
    if (k.pending) {
      out.push_back(Action{Action::Apply, i, *k.pending});
      k.pending.reset();
    } else if (k.silent) {
      out.push_back(Action{Action::SlowDown, i, {}});
    } else if (now - k.last_control_time > stale_after_) {
      fall_silent(k, "control stale");
      out.push_back(Action{Action::SlowDown, i, {}});
    }
  }
  return out;
}

void ControlDesk::fall_silent(KartSlot& k, const char* why) {
  ++k.late;
  k.silent = true;
  k.awaited = false;
  if (late_log_.allow()) spdlog::warn("kart {}: {}; slowing it down until its controls return", k.id, why);
}

void ControlDesk::fill(proto::Rejections& out) const {
  for (const auto& [verdict, set] : kRejectionFields) {
    const auto it = refusals_.find(verdict);
    (out.*set)(it == refusals_.end() ? 0 : it->second);
  }
  out.set_claim_taken(claim_taken_);
  out.set_claim_second_kart(claim_second_kart_);
}

uint64_t ControlDesk::refused() const {
  uint64_t n = claim_taken_ + claim_second_kart_;
  for (const auto& [verdict, count] : refusals_)
    if (verdict != Verdict::Stale) n += count;  // a stale control is late, not bad
  return n;
}

}  // namespace pitwall::sim
