#include "tools/view/replay_frames.h"

#include <stdexcept>

#include "common/config.h"
#include "common/replay.h"
#include "common/textproto.h"
#include "common/track.h"
#include "common/track_info.h"
#include "tools/view/page_data.h"

namespace pitwall::view {
namespace {

template <typename T>
void append_array(std::string& out, const std::vector<T>& items) {
  out += "[";
  for (size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += ",";
    out += to_json(items[i]);
  }
  out += "]";
}

}  // namespace

void FrameBuilder::add(const proto::ReplayRecord& record) {
  if (record.has_header()) {
    const auto& h = record.header();
    if (have_header_) throw std::runtime_error("replay has a second header");
    parse_text(h.config_text(), "replay header config", frames_.config);
    proto::Track spec;
    parse_text(h.track_text(), "replay header track", spec);
    const Track track = Track::from_proto(spec);
    const auto line = racing_line_beside(frames_.config.track(), track);
    frames_.track = make_track_info(track, frames_.config, line ? &*line : nullptr);
    per_state_ = ticks_per_state(frames_.config);
    checkpoints_ = track.num_checkpoints();
    checkpoint_times_.assign(static_cast<size_t>(frames_.config.karts_size()),
                             std::vector<double>(static_cast<size_t>(checkpoints_), -1.0));
    have_header_ = true;
    return;
  }
  if (!have_header_) throw std::runtime_error("replay does not start with a header");
  if (record.has_state()) add_state(record.state());
  if (record.has_plan()) frames_.plans.push_back(record.plan());
  if (record.has_results()) frames_.results = record.results();
}

void FrameBuilder::add_state(const proto::WorldState& state) {
  google::protobuf::RepeatedPtrField<proto::Event> events;
  if (has_pending_) events.Swap(pending_.mutable_events());
  pending_ = state;
  pending_.mutable_events()->Swap(&events);
  for (const auto& e : state.events()) *pending_.add_events() = e;
  has_pending_ = true;
  for (const auto& e : state.events()) {
    const int i = kart_index(frames_.config, e.kart());
    if (e.kind() == proto::Event::CHECKPOINT && i >= 0 && static_cast<int>(e.checkpoint()) < checkpoints_)
      checkpoint_times_[static_cast<size_t>(i)][e.checkpoint()] = e.time();
  }
  for (auto& k : *pending_.mutable_karts()) {
    const int i = kart_index(frames_.config, k.kart());
    if (i < 0) continue;
    k.clear_checkpoint_times();
    for (const double t : checkpoint_times_[static_cast<size_t>(i)]) k.add_checkpoint_times(t);
  }
  if (state.tick() % static_cast<uint64_t>(per_state_) == 0) {
    frames_.states.push_back(std::move(pending_));
    pending_.Clear();
    has_pending_ = false;
  }
}

ReplayFrames FrameBuilder::finish() {
  if (!have_header_) throw std::runtime_error("replay has no header");
  if (has_pending_) frames_.states.push_back(std::move(pending_));
  has_pending_ = false;
  return std::move(frames_);
}

ReplayFrames load_replay_frames(const std::string& path, bool accept_damaged) {
  ReplayReader reader(path);
  FrameBuilder builder;
  proto::ReplayRecord record;
  while (reader.next(record)) builder.add(record);
  if (reader.damaged()) on_damage(path, reader.damage(), accept_damaged);
  return builder.finish();
}

std::string replay_json(const ReplayFrames& frames) {
  std::string out = "{\"race\":" + race_json(frames.config, "replay", {}) + ",\"track\":" + to_json(frames.track);
  out += ",\"states\":";
  append_array(out, frames.states);
  out += ",\"plans\":";
  append_array(out, frames.plans);
  out += ",\"results\":" + (frames.results ? to_json(*frames.results) : std::string("null")) + "}";
  return out;
}

}  // namespace pitwall::view
