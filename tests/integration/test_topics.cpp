// The topics for clients that are not racing agents (viewers, outside
// agents): the track on a transient-local topic, every referee event on a
// reliable topic of its own, and CONTROL_REJECTED for refused controls.
#include <doctest/doctest.h>
#include <google/protobuf/util/message_differencer.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <thread>

#include "common/dds.h"
#include "common/replay.h"
#include "common/track_info.h"
#include "proto/event.pb.h"
#include "race_harness.h"
#include "tools/lib/process.h"

using namespace pitwall;
using namespace pitwall::testing;

namespace {

// Every event on the events topic of `domain`, taken by a reader that sleeps
// `pause` between takes, until `done` and a second more.
std::vector<proto::Event> read_events_slowly(dds::Reader& reader, const std::atomic<bool>& done,
                                             std::chrono::milliseconds pause) {
  std::vector<proto::Event> events;
  const auto take = [&] {
    reader.take([&](const dds::Sample& s) {
      proto::Event e;
      REQUIRE(s.parse(e));
      CHECK(s.kart == e.kart());  // keyed by the event's kart
      events.push_back(e);
    });
  };
  while (!done) {
    std::this_thread::sleep_for(pause);
    take();
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  take();
  return events;
}

std::vector<proto::Event> replay_events(const std::string& path) {
  ReplayReader reader(path);
  proto::ReplayRecord rec;
  std::vector<proto::Event> events;
  while (reader.next(rec))
    if (rec.has_state())
      for (const auto& e : rec.state().events()) events.push_back(e);
  return events;
}

// The events as comparable text, in one order (the topic keeps the order
// per kart only).
std::vector<std::string> sorted_text(const std::vector<proto::Event>& events) {
  std::vector<std::string> out;
  for (const auto& e : events) out.push_back(std::to_string(e.tick()) + " " + e.ShortDebugString());
  std::sort(out.begin(), out.end());
  return out;
}

int count_kind(const std::vector<proto::Event>& events, proto::Event::Kind kind) {
  return static_cast<int>(std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind() == kind; }));
}

}  // namespace

TEST_CASE("a reader that subscribes after the server started gets the track") {
  const auto out = out_dir("track-topic");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.mutable_rules()->set_lane_change_limit(2);
  config.mutable_timing()->set_join_timeout_s(4);  // nobody joins: the server gives up after 4 s
  const std::string path = write_config(config, out);
  ChildProcess server({bin_dir() + "/pitwall-server", "--config", path, "--out", out, "--domain", "115"},
                      out + "/server.log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (read_file(out + "/server.log").find("published track") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(read_file(out + "/server.log").find("published track") != std::string::npos);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // well after the write

  dds::Participant participant(115, "");
  dds::Reader reader(participant, dds::Topic::Track);
  dds::WaitSet ws(participant);
  ws.attach(reader);
  proto::TrackInfo got;
  int samples = 0;
  for (int i = 0; i < 50 && samples == 0; ++i) {
    ws.wait(std::chrono::milliseconds(100));
    reader.take([&](const dds::Sample& s) { samples += s.parse(got); });
  }
  REQUIRE(samples == 1);
  const Track track = Track::load(config.track());
  const auto line = racing_line_beside(config.track(), track);
  REQUIRE(line.has_value());
  const auto expected = make_track_info(track, config, &*line);
  CHECK(got.lane_change_limit() == 2);  // the race's L, not the track's 3
  CHECK(got.checkpoints_size() == 24);
  CHECK(got.racing_line().stations_size() == line->size());
  CHECK(google::protobuf::util::MessageDifferencer::Equals(got, expected));
  CHECK(server.wait().code == 3);  // never started
}

TEST_CASE("a slow events reader receives every event of a race") {
  const auto out = out_dir("events-slow");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.set_laps(2);
  dds::Participant participant(116, "");
  dds::Reader reader(participant, dds::Topic::Events);
  std::atomic<bool> done{false};
  LaunchResult r;
  std::thread racer([&] {
    r = race(write_config(config, out), out, 116);
    done = true;
  });
  const auto events = read_events_slowly(reader, done, std::chrono::milliseconds(400));
  racer.join();
  INFO(r.error);
  REQUIRE(r.ok);
  const auto recorded = replay_events(out + "/race.replay");
  CHECK(count_kind(recorded, proto::Event::FINISH) == 4);
  CHECK(count_kind(recorded, proto::Event::LAP) == 4 * 2);
  CHECK(count_kind(events, proto::Event::FINISH) == 4);
  CHECK(count_kind(events, proto::Event::LAP) == 4 * 2);
  CHECK(count_kind(events, proto::Event::CONTROL_REJECTED) == 0);
  CHECK(events.size() == recorded.size());
  CHECK(sorted_text(events) == sorted_text(recorded));
}

TEST_CASE("a refused control raises CONTROL_REJECTED for the kart it claims, with the reason") {
  const auto out = out_dir("control-rejected");
  auto config = load_race_config(source("configs/race-2v2-oval.race"));
  config.set_laps(1);
  dds::Participant participant(117, "");
  dds::Reader reader(participant, dds::Topic::Events);
  ChildProcess injector({bin_dir() + "/pitwall-inject", "--domain", "117", "--kart", "1", "--rounds", "5"},
                        out + "/inject.log");
  std::atomic<bool> done{false};
  LaunchResult r;
  std::thread racer([&] {
    r = race(write_config(config, out), out, 117);
    done = true;
  });
  const auto events = read_events_slowly(reader, done, std::chrono::milliseconds(100));
  racer.join();
  INFO(r.error);
  INFO(tail_file(out + "/inject.log", 10));
  REQUIRE(injector.wait().ok());
  REQUIRE(r.ok);
  std::map<uint32_t, uint64_t> refused;  // key -> refusals the events stand for
  std::map<uint32_t, std::string> reasons;
  for (const auto& e : events) {
    if (e.kind() != proto::Event::CONTROL_REJECTED) continue;
    CHECK(e.count() >= 1);
    CHECK_FALSE(e.detail().empty());
    refused[e.kart()] += e.count();
    reasons[e.kart()] += e.detail() + "\n";
  }
  const auto& rej = r.results.rejected();
  // The injector sends 5 rounds as soon as it matches the server's reader;
  // on a loaded machine the first round was once lost while the server was
  // starting (CI: 4 of 5), so between 1 and 5 of each kind are refused.
  // The injector does not own kart 1: its three bad controls a round for
  // kart 1 are refused for that (not_owner), its control for kart 999 as unknown.
  CHECK(rej.not_owner() >= 3);
  CHECK(rej.not_owner() <= 15);
  CHECK(rej.unknown_kart() >= 1);
  CHECK(rej.unknown_kart() <= 5);
  // Every refusal is reported, to the key it claimed (agents' stale controls, if any, to theirs).
  uint64_t total = 0;
  for (const auto& [key, n] : refused) total += n;
  CHECK(total ==
        rej.malformed() + rej.non_finite() + rej.out_of_range() + rej.unknown_kart() + rej.stale() + rej.not_owner());
  CHECK(refused[1] >= rej.not_owner());
  CHECK(refused[999] == rej.unknown_kart());
  INFO(reasons[1]);
  CHECK(reasons[1].find("which does not own it") != std::string::npos);  // the first of a round is sent at once
  CHECK(reasons[999].find("unknown kart") != std::string::npos);
  // Rejections stay out of the replay.
  CHECK(count_kind(replay_events(out + "/race.replay"), proto::Event::CONTROL_REJECTED) == 0);
}
