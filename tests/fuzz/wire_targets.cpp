// Fuzz targets of the wire messages: what the server and an agent do with
// a DDS sample (its envelope key and protobuf payload), called without DDS
// (tests/fuzz/targets.h). The input is a sequence of samples.
#include <chrono>
#include <cstring>
#include <string>

#include "agents/control_loop.h"
#include "agents/controller.h"
#include "common/config.h"
#include "common/textproto.h"
#include "common/track.h"
#include "proto/control.pb.h"
#include "proto/plan.pb.h"
#include "proto/world.pb.h"
#include "server/control_desk.h"
#include "server/recorder.h"
#include "tests/fuzz/targets.h"

namespace pitwall::fuzz {
namespace {

// The race both sides are in: two karts on the oval, lockstep or real time.
proto::RaceConfig race(proto::Mode mode) {
  proto::RaceConfig c;
  parse_text(R"(name: "fuzz" track: ")" PITWALL_SOURCE_DIR R"(/tracks/oval.track" laps: 2 seed: 7
                karts { id: 1 team: 1 controller: "lane-follower" }
                karts { id: 7 team: 2 controller: "lane-follower" params { key: "lane" value: "0" } })",
             "fuzz race", c);
  c.set_mode(mode);
  validate(c);
  return c;
}

const Track& oval() {
  static const Track t = Track::load(PITWALL_SOURCE_DIR "/tracks/oval.track");
  return t;
}

// Reads the input front to back; past its end every read gives zeros.
class Input {
 public:
  explicit Input(std::string_view b) : b_(b) {}
  bool done() const { return b_.empty(); }
  uint32_t take(size_t n) {
    uint32_t v = 0;
    n = std::min(n, b_.size());
    std::memcpy(&v, b_.data(), n);
    b_.remove_prefix(n);
    return v;
  }
  std::string_view bytes(size_t n) {
    const auto out = b_.substr(0, n);
    b_.remove_prefix(out.size());
    return out;
  }

 private:
  std::string_view b_;
};

// The server's side of one race: its control desk and recorder (no replay file).
struct ServerSide {
  explicit ServerSide(proto::Mode mode)
      : config(race(mode)), desk(config), recorder(config, oval(), ServerOptions{".", false}) {
    desk.update_racing(0, {true, true});
    if (config.mode() == proto::MODE_LOCKSTEP)
      desk.open_tick(0);
    else
      desk.start(now);
  }
  // As race_server.cpp's handle_control, take_announces and take_plans.
  void control(uint32_t key, std::string_view payload) {
    proto::Control c;
    const bool parsed = c.ParseFromArray(payload.data(), static_cast<int>(payload.size()));
    (void)desk.offer(parsed, c, key, now, tick);
  }
  void announce(uint32_t key, std::string_view payload) const {
    proto::Announce a;
    if (!a.ParseFromArray(payload.data(), static_cast<int>(payload.size())) || a.kart() != key) return;
    const int i = kart_index(config, a.kart());
    if (i >= 0) (void)(a.team() == config.karts(i).team());
  }
  void plan(uint32_t key, std::string_view payload) {
    proto::Plan p;
    if (!p.ParseFromArray(payload.data(), static_cast<int>(payload.size())) || p.kart() != key) return;
    if (kart_index(config, p.kart()) >= 0) recorder.plan(std::move(p));
  }
  // One tick of the race: close the tick (lockstep) or take what is due.
  void step() {
    now += std::chrono::milliseconds(10);
    const auto actions = config.mode() == proto::MODE_LOCKSTEP ? desk.close_tick() : desk.due(now);
    for (const auto& a : actions)
      if (a.kind == sim::Action::Apply) recorder.control(a.control);
    tick += static_cast<uint64_t>(ticks_per_state(config));
    desk.update_racing(tick, {true, true});
    recorder.flush_plans(tick, desk.karts());
    if (config.mode() == proto::MODE_LOCKSTEP) desk.open_tick(tick);
    (void)desk.due_notices(now);
  }

  proto::RaceConfig config;
  sim::ControlDesk desk;
  sim::Recorder recorder;
  std::chrono::steady_clock::time_point now{};
  uint64_t tick = 0;
};

}  // namespace

// Samples: [topic % 4: 1 byte][key: 4 bytes][size: 2 bytes][payload], topic
// 0 control, 1 announce, 2 plan, 3 a tick passes. Both modes see them all.
void server_wire(std::string_view bytes) {
  ServerSide lockstep(proto::MODE_LOCKSTEP), realtime(proto::MODE_REALTIME);
  Input in(bytes);
  while (!in.done()) {
    const uint32_t topic = in.take(1) % 4, key = in.take(4);
    const std::string_view payload = in.bytes(in.take(2));
    for (ServerSide* s : {&lockstep, &realtime}) {
      if (topic == 0) s->control(key, payload);
      if (topic == 1) s->announce(key, payload);
      if (topic == 2) s->plan(key, payload);
      if (topic == 3) s->step();
    }
  }
  for (ServerSide* s : {&lockstep, &realtime}) {
    s->desk.end(s->tick);
    (void)s->desk.drain_notices();
  }
}

// State samples: [size: 2 bytes][payload], each handled as agents/agent.cpp's
// on_states does, by kart 7's control loop (a lane follower) in lockstep.
void agent_wire(std::string_view bytes) {
  static const proto::RaceConfig config = race(proto::MODE_LOCKSTEP);
  const int index = 1;
  ControlLoop loop(make_controller(oval(), config, index), config, index, [](const proto::Plan&) {});
  int64_t last_tick = -1;
  Input in(bytes);
  proto::WorldState state;
  while (!in.done()) {
    const std::string_view payload = in.bytes(in.take(2));
    if (!state.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) continue;
    if (state.phase() == proto::PHASE_WAITING || state.phase() == proto::PHASE_FINISHED) continue;
    if (static_cast<int64_t>(state.tick()) <= last_tick || index >= state.karts_size()) continue;
    last_tick = static_cast<int64_t>(state.tick());
    if (state.karts(index).finished() || state.karts(index).dnf()) continue;
    (void)loop.on_state(state);
  }
}

}  // namespace pitwall::fuzz
