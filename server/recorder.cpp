#include "server/recorder.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/json.h"
#include "common/config.h"
#include "common/textproto.h"

namespace pitwall::sim {

Recorder::Recorder(const proto::RaceConfig& config, const Track& track, const ServerOptions& options)
    : config_(config), options_(options) {
  if (!options_.write_replay) return;
  std::filesystem::create_directories(options_.out_dir);
  replay_ = std::make_unique<ReplayWriter>(options_.out_dir + "/race.replay");
  proto::ReplayRecord rec;
  auto* h = rec.mutable_header();
  h->set_format("pitwall-replay-1");
  h->set_config_text(to_text(config_));
  h->set_track_text(to_text(track.spec()));
  replay_->write(rec);
}

void Recorder::control(const proto::Control& c) {
  if (!replay_) return;
  proto::ReplayRecord rec;
  *rec.mutable_control() = c;
  replay_->write(rec);
}

void Recorder::step(const RaceSim& sim, const std::vector<proto::Event>& events) {
  for (const auto& e : events) log_event(e);
  if (replay_) {
    proto::ReplayRecord rec;
    auto* st = rec.mutable_state();
    sim.fill_state(*st);
    for (auto& k : *st->mutable_karts()) k.clear_checkpoint_times();  // derivable from the events
    for (const auto& e : events) *st->add_events() = e;
    replay_->write(rec);
  }
  progress_log(sim);
}

void Recorder::plan(proto::Plan p) {
  const auto key = std::make_pair(p.effective_tick(), p.kart());
  pending_plans_.emplace(key, std::move(p));
}

size_t Recorder::pending_plans(uint32_t kart) const {
  size_t n = 0;
  for (const auto& [key, plan] : pending_plans_) n += key.second == kart;
  return n;
}

void Recorder::flush_plans(uint64_t upto, const std::vector<KartSlot>& karts) {
  while (!pending_plans_.empty() && pending_plans_.begin()->first.first <= upto) {
    const auto& [effective, kart] = pending_plans_.begin()->first;
    const int i = kart_index(config_, kart);
    if (replay_ && effective < karts[static_cast<size_t>(i)].stop_tick) {
      proto::ReplayRecord rec;
      *rec.mutable_plan() = pending_plans_.begin()->second;
      replay_->write(rec);
    }
    pending_plans_.erase(pending_plans_.begin());
  }
}

void Recorder::published(uint64_t tick, time_point now) {
  publish_time_[tick] = now;
  if (publish_time_.size() > 256) publish_time_.erase(publish_time_.begin());
}

void Recorder::answered(uint64_t tick, time_point now) {
  const auto it = publish_time_.find(tick);
  if (it != publish_time_.end())
    latency_us_.push_back(static_cast<float>(std::chrono::duration<double, std::micro>(now - it->second).count()));
}

namespace {

// The race log's line for each kind of event it shows: the level and the
// text after "t=<time>", its fields named (kart, other, count, position, lap).
struct EventLine {
  proto::Event::Kind kind;
  spdlog::level::level_enum level;
  const char* text;
};

constexpr EventLine kEventLines[] = {
    {proto::Event::COLLISION, spdlog::level::info, "collision: {kart} at fault against {other}"},
    {proto::Event::ILLEGAL_LANE_CHANGE, spdlog::level::info,
     "illegal lane change by {kart} at checkpoint {checkpoint} ({count} on this straight)"},
    {proto::Event::TRACK_LIMIT, spdlog::level::info, "{kart} touched a wall"},
    {proto::Event::FINISH, spdlog::level::info, "{kart} finished P{position}"},
    {proto::Event::DNF, spdlog::level::info, "{kart} did not finish"},
    {proto::Event::LAP, spdlog::level::debug, "{kart} completed lap {lap}"},
};

}  // namespace

void Recorder::log_event(const proto::Event& e) const {
  const auto kname = [&](uint32_t id) {
    const int i = kart_index(config_, id);
    return i < 0 ? std::to_string(id) : kart_name(config_.karts(i));
  };
  const auto* line = std::find_if(std::begin(kEventLines), std::end(kEventLines),
                                  [&](const EventLine& l) { return l.kind == e.kind(); });
  if (line == std::end(kEventLines)) {
    spdlog::trace("t={:.2f} event {} kart {}", e.time(), static_cast<int>(e.kind()), e.kart());
    return;
  }
  if (!spdlog::should_log(line->level)) return;
  const std::string text =
      fmt::format(fmt::runtime(line->text), fmt::arg("kart", kname(e.kart())), fmt::arg("other", kname(e.other())),
                  fmt::arg("count", e.count()), fmt::arg("position", e.position()), fmt::arg("lap", e.lap()),
                  fmt::arg("checkpoint", e.checkpoint()));
  spdlog::log(line->level, "t={:.2f} {}", e.time(), text);
}

void Recorder::progress_log(const RaceSim& sim) const {
  const uint64_t every = static_cast<uint64_t>(std::lround(10.0 * config_.timing().physics_hz()));
  if (sim.tick() % every != 0) return;
  int best = 0;
  for (int i = 1; i < sim.num_karts(); ++i)
    if (sim.referee().kart(i).progress > sim.referee().kart(best).progress) best = i;
  const auto& lead = sim.referee().kart(best);
  spdlog::info("t={:.0f} s: leader {} on lap {}/{}", sim.time(), kart_name(config_.karts(best)),
               std::min<int>(lead.lap + 1, static_cast<int>(config_.laps())), config_.laps());
}

void Recorder::close(proto::Results& results, double wall_time_s) {
  if (replay_) {
    proto::ReplayRecord rec;
    *rec.mutable_results() = results;
    replay_->write(rec);
    replay_->finish();
  }
  results.set_wall_time(wall_time_s);
  write_latency(results);
}

void Recorder::write_latency(proto::Results& results) {
  if (latency_us_.empty()) return;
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

void Recorder::write_results_json(const proto::Results& results) const {
  proto::Results sealed = results;
  seal(sealed);
  const std::string json = to_json(sealed, {.pretty = true, .defaults = true});
  std::filesystem::create_directories(options_.out_dir);
  const std::string path = options_.out_dir + "/results.json";
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << json;
    if (!out) throw std::runtime_error(tmp + ": cannot write");
  }
  std::filesystem::rename(tmp, path);  // atomic: readers see all or nothing
}

}  // namespace pitwall::sim
