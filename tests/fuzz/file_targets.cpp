// Fuzz targets of the files the tools read back: replays and records
// (tests/fuzz/targets.h).
#include <google/protobuf/util/json_util.h>

#include <string>
#include <vector>

#include "common/integrity.h"
#include "common/replay.h"
#include "common/textproto.h"
#include "tests/fuzz/targets.h"
#include "tools/lib/launch.h"
#include "tools/tournament/metrics.h"
#include "tools/view/replay_frames.h"

namespace pitwall::fuzz {

// As pitwall-render and pitwall-tournament --recompute-metrics read a
// replay: every record, the header's config and track text, the plan metric.
void replay(std::string_view bytes) {
  auto reader = ReplayReader::from_bytes(std::string(bytes));
  std::vector<proto::ReplayRecord> records;
  proto::ReplayRecord rec;
  bool lockstep = false;
  while (reader.next(rec)) {
    if (rec.has_header()) {
      proto::RaceConfig config;
      proto::Track track;
      parse_text(rec.header().config_text(), "fuzz.replay (config)", config);
      parse_text(rec.header().track_text(), "fuzz.replay (track)", track);
      lockstep = config.mode() == proto::MODE_LOCKSTEP;
    }
    if (rec.has_plan() || rec.has_state()) records.push_back(rec);
  }
  (void)reader.damage();
  (void)tournament::plan_tracking(records, tournament::kLaneDeadZone, lockstep);
}

// As pitwall-view --replay reads one: every record into the page's frames
// (the header's track is built, its racing line read: slower per input).
void replay_view(std::string_view bytes) {
  auto reader = ReplayReader::from_bytes(std::string(bytes));
  view::FrameBuilder frames;
  proto::ReplayRecord rec;
  while (reader.next(rec)) frames.add(rec);
  (void)view::replay_json(frames.finish());
}

// As the tournament reads a race's result.json and pitwall-race its
// results.json: the JSON, its digest, the report and the table.
void record(std::string_view bytes) {
  const std::string json(bytes);
  proto::RaceRecord r;
  if (google::protobuf::util::JsonStringToMessage(json, &r).ok()) {
    (void)seal_problem(r);
    proto::Schedule schedule;
    *schedule.add_races() = r.race();
    (void)tournament::build_report(schedule, {r});
  }
  proto::Results results;
  if (google::protobuf::util::JsonStringToMessage(json, &results).ok()) {
    (void)seal_problem(results);
    (void)format_results(results);
  }
}

}  // namespace pitwall::fuzz
