// Running a tournament: every scheduled race as real server + agent processes
// (launch_race), several at once, each result written atomically to
// OUT/races/<id>/result.json; reruns skip finished races; a failed race is
// retried once and then recorded as failed with its logs kept.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "proto/tournament.pb.h"
#include "tools/tournament/schedule.h"

namespace pitwall::tournament {

struct RunOptions {
  std::string out_dir;
  std::string bin_dir;                        // pitwall-server / pitwall-agent; empty: beside this executable
  int workers = 0;                            // 0: the spec's
  std::string lock_dir = default_lock_dir();  // DDS domain locks (private to this user)
};

// Numbers of one run (this process), for the summary line.
struct RunSummary {
  uint32_t scheduled = 0;  // races of the whole tournament
  uint32_t finished = 0;   // with a finished record now (this run or before)
  uint32_t failed = 0;     // recorded as failed now
  uint32_t missing = 0;    // no record
  uint32_t skipped = 0;    // already finished before this run
  uint32_t ran = 0;        // raced by this run
  uint32_t retried = 0;    // needed a second attempt
  double wall_s = 0;
  bool interrupted = false;
  std::string line() const;  // "N scheduled, N finished, N failed, ..."
};

// OUT/schedule.json (written when missing or different) and the schedule.
proto::Schedule prepare_schedule(const proto::TournamentSpec& spec, const std::string& out_dir);
proto::Schedule load_schedule(const std::string& out_dir);  // throws when absent

std::string race_dir(const std::string& out_dir, const proto::ScheduledRace& race);
// A record read back: absent, whole, or damaged (`damage` says how; `record`
// holds what parsed, if anything).
struct ReadRecord {
  std::string path;
  std::optional<proto::RaceRecord> record;
  std::string damage;
};
ReadRecord read_record(const std::string& out_dir, const proto::ScheduledRace& race);
// The race's record when it exists and is whole; a damaged one is warned
// about and counts as absent (the runner races it again).
std::optional<proto::RaceRecord> load_record(const std::string& out_dir, const proto::ScheduledRace& race);
// True when a finished record exists for this race with the config it would get now.
bool is_done(const proto::Schedule& schedule, const std::string& out_dir, const proto::ScheduledRace& race);
// Every record of the schedule's races (finished and failed). A damaged
// one throws DamagedFile, unless `accept_damaged`: then it is warned about
// and what parsed is used.
std::vector<proto::RaceRecord> load_records(const proto::Schedule& schedule, const std::string& out_dir,
                                            bool accept_damaged = false);

// Runs one race (two attempts at most) on `domain` and writes its record.
proto::RaceRecord run_race(const proto::Schedule& schedule, const proto::ScheduledRace& race, uint32_t domain,
                           const RunOptions& opt, const std::atomic<bool>& stop);

// The local backend: the races not done yet, `workers` at a time; then the
// report. SIGINT / SIGTERM stop it cleanly (running races are abandoned, their
// processes ended, nothing half-written).
RunSummary run_local(const proto::Schedule& schedule, const RunOptions& opt);
// One array task: races task_range(task, batch) one after another.
RunSummary run_task(const proto::Schedule& schedule, uint32_t task, const RunOptions& opt);
// The report from the records under OUT (report.md/.csv/.json, charts).
// `recompute`: first recompute every finished record's team metrics from its
// race.race and race.replay (after a change of the metric) and rewrite it.
// Damaged records and replays throw DamagedFile unless `accept_damaged`.
proto::TournamentReport aggregate_dir(const proto::Schedule& schedule, const std::string& out_dir,
                                      bool recompute = false, bool accept_damaged = false);

}  // namespace pitwall::tournament
