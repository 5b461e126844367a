#include "tools/view/live.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <stdexcept>

#include "common/config.h"
#include "common/track.h"
#include "common/track_info.h"
#include "proto/event.pb.h"
#include "proto/plan.pb.h"
#include "proto/results.pb.h"
#include "proto/track_info.pb.h"
#include "tools/view/page_data.h"

namespace pitwall::view {
namespace {

// With a keystore the viewer watches as a spectator, or drives one kart
// with that kart's identity (one participant, one identity).
dds::Identity viewer_identity(const proto::RaceConfig& config, const std::vector<uint32_t>& drive) {
  if (!config.transport().has_keystore()) return {};
  if (drive.size() > 1)
    throw std::invalid_argument("a race with a keystore: one viewer drives at most one kart (its kart's identity)");
  return dds::race_identity(config, drive.empty() ? dds::kSpectatorIdentity : dds::kart_partition(drive[0]));
}

}  // namespace

LiveView::LiveView(const proto::RaceConfig& config, std::vector<uint32_t> drive, SseHub& hub)
    : config_(config),
      drive_(std::move(drive)),
      hub_(hub),
      participant_(config.transport().domain(), config.transport().cyclone_config(), viewer_identity(config, drive_)) {
  if (!drive_.empty() && config_.mode() != proto::MODE_REALTIME)
    throw std::invalid_argument("karts are driven from the page in real-time races only (mode: MODE_REALTIME)");
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  for (const auto id : drive_) {
    const int i = kart_index(config_, id);
    if (i < 0) throw std::invalid_argument("kart " + std::to_string(id) + " is not in the race config");
    drivers_.emplace(id, HumanDriver{});
    auto& a = hello_[id];
    a.set_kart(id);
    a.set_team(config_.karts(i).team());
    a.set_controller(config_.karts(i).controller());
    a.set_host(host);
    a.set_pid(static_cast<uint32_t>(getpid()));
  }
  hub_.log("race", race_json(config_, "live", drive_));
  if (!drive_.empty()) {
    announce_ = std::make_unique<dds::Writer>(participant_, dds::Topic::Announce);
    controls_ = std::make_unique<dds::Writer>(participant_, dds::Topic::Control);
    for (const auto& [id, a] : hello_) announce_->write(id, a);
  }
  using dds::Topic;
  const auto add = [&](Topic t, void (LiveView::*handler)(dds::Reader&)) {
    readers_.push_back(std::make_unique<dds::Reader>(participant_, t, false,
                                                     [this, handler](dds::Reader& r) { (this->*handler)(r); }));
    return readers_.back().get();
  };
  add(Topic::Track, &LiveView::on_track);
  events_reader_ = add(Topic::Events, &LiveView::on_events);
  add(Topic::Results, &LiveView::on_results);
  add(Topic::Plan, &LiveView::on_plans);
  add(Topic::State, &LiveView::on_state);  // best effort: the server never waits for the viewer
  spdlog::info("watching domain {}{}", config_.transport().domain(),
               drive_.empty() ? "" : fmt::format(", driving {} kart(s)", drive_.size()));
}

LiveView::~LiveView() { readers_.clear(); }  // waits for callbacks in progress

double LiveView::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void LiveView::track_fallback() {
  if (track_seen_) return;
  spdlog::warn("no track from the server yet: drawing the config's track file");
  const Track track = Track::load(config_.track());
  const auto line = racing_line_beside(config_.track(), track);
  hub_.log("track", to_json(make_track_info(track, config_, line ? &*line : nullptr)));
}

bool LiveView::set_input(uint32_t kart, const DriveInput& input, std::string& error) {
  std::lock_guard lock(drivers_mutex_);
  const auto it = drivers_.find(kart);
  if (it == drivers_.end()) {
    error = "kart " + std::to_string(kart) + " is not driven from this view";
    return false;
  }
  it->second.set_input(input, now_s());
  return true;
}

void LiveView::on_state(dds::Reader& reader) {
  reader.take([&](const dds::Sample& s) {
    if (!s.parse(state_)) {
      if (bad_log_.allow()) spdlog::warn("malformed state sample");
      return;
    }
    if (state_.phase() == proto::PHASE_WAITING) announce_missing(state_);
    if (state_.phase() == proto::PHASE_RUNNING) drive(state_);
    // Events come on their own reliable topic; those riding the state are
    // shown only when no server publishes that topic.
    if (events_reader_->matched() == 0)
      for (const auto& e : state_.events()) hub_.log("event", to_json(e));
    state_.clear_events();
    if (hub_.watchers() > 0) hub_.state(to_json(state_));
  });
}

void LiveView::announce_missing(const proto::WorldState& state) {
  for (const auto& [id, a] : hello_)
    if (std::find(state.joined().begin(), state.joined().end(), id) == state.joined().end()) announce_->write(id, a);
}

void LiveView::drive(const proto::WorldState& state) {
  if (drivers_.empty() || static_cast<int64_t>(state.tick()) <= last_tick_) return;
  last_tick_ = static_cast<int64_t>(state.tick());
  const double period = 1.0 / config_.timing().state_hz();
  std::lock_guard lock(drivers_mutex_);
  for (const auto& k : state.karts()) {
    const auto it = drivers_.find(k.kart());
    if (it == drivers_.end() || k.finished() || k.dnf()) continue;
    const Controls c = it->second.next(now_s(), period);
    proto::Control msg;
    msg.set_kart(k.kart());
    msg.set_tick(state.tick());
    msg.set_throttle(c.throttle);
    msg.set_steer(c.steer);
    controls_->write(k.kart(), msg);
    ++controls_sent_;
  }
}

template <class Msg, class Use>
void LiveView::take_parsed(dds::Reader& reader, const char* what, Use&& use) {
  reader.take([&](const dds::Sample& s) {
    Msg m;
    if (s.parse(m))
      use(m, s);
    else if (bad_log_.allow())
      spdlog::warn("malformed {} sample (key {})", what, s.kart);
  });
}

void LiveView::on_events(dds::Reader& reader) {
  take_parsed<proto::Event>(reader, "event",
                            [&](const proto::Event& e, const dds::Sample&) { hub_.log("event", to_json(e)); });
}

void LiveView::on_plans(dds::Reader& reader) {
  take_parsed<proto::Plan>(reader, "plan", [&](const proto::Plan& p, const dds::Sample& s) {
    if (p.kart() == s.kart)
      hub_.plan(p.kart(), to_json(p));
    else if (bad_log_.allow())
      spdlog::warn("plan for kart {} under key {}: dropped", p.kart(), s.kart);
  });
}

void LiveView::on_results(dds::Reader& reader) {
  take_parsed<proto::Results>(reader, "results", [&](const proto::Results& r, const dds::Sample&) {
    hub_.log("results", to_json(r));
    results_seen_ = true;
    spdlog::info("results received");
  });
}

void LiveView::on_track(dds::Reader& reader) {
  take_parsed<proto::TrackInfo>(reader, "track", [&](const proto::TrackInfo& t, const dds::Sample&) {
    hub_.log("track", to_json(t));
    track_seen_ = true;
  });
}

}  // namespace pitwall::view
