#include "tools/tournament/runner.h"

#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "common/json.h"
#include "common/config.h"
#include "common/integrity.h"
#include "common/textproto.h"
#include "tools/lib/launch.h"
#include "tools/lib/process.h"
#include "tools/lib/stop_signals.h"
#include "tools/tournament/log.h"
#include "tools/tournament/metrics.h"
#include "tools/tournament/report.h"
#include "tools/tournament/schedule.h"

namespace pitwall::tournament {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string to_json(const google::protobuf::Message& m) { return pitwall::to_json(m, {.pretty = true}); }

// A record as written: with its digest.
std::string sealed_json(proto::RaceRecord rec) {
  seal(rec);
  return to_json(rec);
}

// Why the file at `path` is not that message's JSON; empty when it is (m filled).
std::string parse_problem(const std::string& path, google::protobuf::Message& m) {
  try {
    parse_json(read_file(path), m, path);
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

std::string hostname() {
  char h[256] = {0};
  if (::gethostname(h, sizeof h - 1) != 0) return "?";
  return h;
}

std::string hms(double s) {
  if (!(s >= 0) || s > 1e8) return "--:--:--";
  const long t = std::lround(s);
  char b[32];
  std::snprintf(b, sizeof b, "%02ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return b;
}

std::vector<std::string> cmdline_of(const std::string& pid) {
  const std::string all = read_proc(pid, "cmdline");
  std::vector<std::string> args;
  std::string cur;
  for (char c : all) {
    if (c == '\0') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  return args;
}

// Server and agent processes of an earlier, killed run (they name a race's
// config or folder under `dir` on their command line): ended by pid so they
// cannot join a rerun on the same DDS domain.
void end_leftovers(const std::string& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string pid = entry.path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const auto args = cmdline_of(pid);
    if (args.empty()) continue;
    const std::string exe = fs::path(args[0]).filename().string();
    if (exe != "pitwall-server" && exe != "pitwall-agent") continue;
    bool ours = false;
    for (const auto& a : args) ours = ours || a == dir || a.rfind(dir + "/", 0) == 0;
    if (!ours) continue;
    const pid_t p = static_cast<pid_t>(std::stol(pid));
    tlog().warn("ending {} (pid {}) left over from an earlier run of {}", exe, p, dir);
    ::kill(p, SIGKILL);
  }
}

// What a stopped run (SIGINT / SIGTERM, tools/lib/stop_signals.h) logs.
constexpr const char* kOnStop = "unfinished races are abandoned and will run again on the next run";

std::map<uint32_t, TeamInfo> team_info(const proto::RaceConfig& config, const proto::ScheduledRace& race) {
  std::map<uint32_t, TeamInfo> out;
  for (const auto& k : config.karts())
    out[k.team()] = TeamInfo{k.team() == 1 ? race.team_a() : race.team_b(), k.controller()};
  return out;
}

struct Progress {
  std::mutex mutex;
  uint32_t total = 0, finished = 0, failed = 0, done_before = 0, ran = 0;
  Clock::time_point start = Clock::now();

  void report(const proto::RaceRecord& r, int running) {
    std::lock_guard<std::mutex> lock(mutex);
    ++ran;
    (r.status() == "finished" ? finished : failed) += 1;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const uint32_t done = finished + failed;
    const double per_race = elapsed / std::max(1u, ran);
    const double eta = per_race * (total - done);
    tlog().info("[{}/{}] {} finished, {} failed, {} running, {:.0f} races/h, ETA {} | {} {} ({:.1f} s)", done, total,
                finished, failed, running, ran / std::max(1e-9, elapsed) * 3600.0, hms(eta), r.race().id(), r.status(),
                r.wall_time_s());
  }
};

// Holds OUT/.runner.lock: one local runner per output folder at a time.
class FolderLock {
 public:
  explicit FolderLock(const std::string& out_dir) {
    const std::string path = out_dir + "/.runner.lock";
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0 || ::flock(fd_, LOCK_EX | LOCK_NB) != 0)
      throw std::runtime_error("another pitwall-tournament is running on " + out_dir + " (" + path + " is locked)");
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

RunSummary finish_summary(const proto::Schedule& schedule, const std::string& out_dir, RunSummary s,
                          Clock::time_point start) {
  s.scheduled = static_cast<uint32_t>(schedule.races_size());
  s.finished = s.failed = s.missing = 0;
  for (const auto& race : schedule.races()) {
    const auto rec = load_record(out_dir, race);
    if (!rec)
      ++s.missing;
    else if (rec->status() == "finished")
      ++s.finished;
    else
      ++s.failed;
  }
  s.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return s;
}

}  // namespace

std::string RunSummary::line() const {
  char b[512];
  std::snprintf(
      b, sizeof b,
      "%u scheduled, %u finished, %u failed, %u missing; this run: %u raced (%u retried), %u skipped as done, %s%s",
      scheduled, finished, failed, missing, ran, retried, skipped, hms(wall_s).c_str(),
      interrupted ? " (interrupted)" : "");
  std::string out = b;
  if (ran > 0 && wall_s > 0) {
    std::snprintf(b, sizeof b, ", %.0f races/h", ran / wall_s * 3600.0);
    out += b;
  }
  return out;
}

namespace {

// OUT/keystore for make_keystore, made once: in a folder of its own, then
// renamed into place (concurrent pods: the first one's stays).
std::string run_keystore(const proto::TournamentSpec& spec, const std::string& out_dir) {
  const std::string ks = fs::absolute(out_dir + "/keystore").lexically_normal().string();
  if (fs::exists(ks + "/keystore.txt")) return ks;
  const std::string tmp = ks + ".tmp." + std::to_string(getpid());
  fs::remove_all(tmp);
  const uint32_t karts = 2 * spec.teams(0).karts();
  ChildProcess keys({executable_dir() + "/pitwall-keys", "create", tmp, "--karts", "1-" + std::to_string(karts),
                     "--protect", spec.make_keystore()},
                    out_dir + "/keystore.log");
  if (!keys.wait().ok()) throw std::runtime_error("pitwall-keys failed: " + tail_file(out_dir + "/keystore.log", 5));
  std::error_code ec;
  fs::rename(tmp, ks, ec);
  fs::remove_all(tmp);
  if (!fs::exists(ks + "/keystore.txt")) throw std::runtime_error("could not make " + ks + ": " + ec.message());
  tlog().info("races run with the keystore {} ({})", ks, spec.make_keystore());
  return ks;
}

}  // namespace

proto::Schedule prepare_schedule(const proto::TournamentSpec& given, const std::string& out_dir) {
  proto::TournamentSpec spec = given;
  if (spec.has_make_keystore()) spec.set_keystore(run_keystore(spec, out_dir));
  const proto::Schedule schedule = make_schedule(spec);
  fs::create_directories(out_dir + "/races");
  const std::string path = out_dir + "/schedule.json";
  const std::string json = to_json(schedule);
  if (!fs::exists(path) || read_file(path) != json) write_atomically(path, json);
  return schedule;
}

proto::Schedule load_schedule(const std::string& out_dir) {
  const std::string path = out_dir + "/schedule.json";
  proto::Schedule s;
  if (!fs::exists(path)) throw std::runtime_error(path + " does not exist (run with --spec first)");
  if (const auto problem = parse_problem(path, s); !problem.empty())
    throw std::runtime_error("not a tournament schedule: " + problem);
  return s;
}

std::string race_dir(const std::string& out_dir, const proto::ScheduledRace& race) {
  return out_dir + "/races/" + race.id();
}

ReadRecord read_record(const std::string& out_dir, const proto::ScheduledRace& race) {
  ReadRecord out;
  out.path = race_dir(out_dir, race) + "/result.json";
  std::error_code ec;
  if (!fs::exists(out.path, ec)) return out;
  proto::RaceRecord r;
  if (const auto problem = parse_problem(out.path, r); !problem.empty()) {
    out.damage = "corrupt record: not a race record in JSON (" + problem + ")";
    return out;
  }
  if (r.race().id() != race.id())
    out.damage = "the record of race " + r.race().id() + ", not " + race.id();
  else if (const auto problem = seal_problem(r); !problem.empty())
    out.damage = "record " + problem;
  out.record = std::move(r);
  return out;
}

std::optional<proto::RaceRecord> load_record(const std::string& out_dir, const proto::ScheduledRace& race) {
  auto r = read_record(out_dir, race);
  if (r.damage.empty()) return std::move(r.record);
  tlog().warn("{}: {}; the race will run again", r.path, r.damage);
  return std::nullopt;
}

bool is_done(const proto::Schedule& schedule, const std::string& out_dir, const proto::ScheduledRace& race) {
  const auto rec = load_record(out_dir, race);
  if (!rec || rec->status() != "finished") return false;
  const std::string want = config_digest(race_config(schedule.spec(), race, 0));
  if (rec->config_digest() != want) {
    tlog().warn("{}: recorded with another config (the spec changed); it will run again", race.id());
    return false;
  }
  return true;
}

std::vector<proto::RaceRecord> load_records(const proto::Schedule& schedule, const std::string& out_dir,
                                            bool accept_damaged) {
  std::vector<proto::RaceRecord> out;
  for (const auto& race : schedule.races()) {
    auto r = read_record(out_dir, race);
    if (!r.damage.empty()) on_damage(r.path, r.damage, accept_damaged);
    if (r.record && r.record->race().id() == race.id()) out.push_back(std::move(*r.record));
  }
  return out;
}

proto::RaceRecord run_race(const proto::Schedule& schedule, const proto::ScheduledRace& race, uint32_t domain,
                           const RunOptions& opt, const std::atomic<bool>& stop) {
  const auto& spec = schedule.spec();
  const std::string dir = fs::absolute(race_dir(opt.out_dir, race)).lexically_normal().string();
  end_leftovers(dir);
  fs::create_directories(dir);
  fs::remove(dir + "/result.json");
  const proto::RaceConfig config = race_config(spec, race, domain);
  const std::string config_path = dir + "/race.race";
  write_atomically(config_path, to_text(config));
  if (const auto notice = external_karts_notice(config, domain, executable_dir()); !notice.empty())
    tlog().info("{}: {}", race.id(), notice);

  proto::RaceRecord rec;
  *rec.mutable_race() = race;
  rec.set_config_digest(config_digest(config));
  rec.set_domain(domain);
  rec.set_host(hostname());
  const auto start = Clock::now();
  std::string errors;
  for (uint32_t attempt = 1; attempt <= 2 && !stop; ++attempt) {
    rec.set_attempts(attempt);
    LaunchOptions lo;
    lo.config_path = config_path;
    lo.out_dir = dir;
    lo.domain = static_cast<int>(domain);
    lo.bin_dir = opt.bin_dir;
    lo.log_level = spec.log_level();
    lo.timeout_s = spec.race_timeout_s();
    lo.render = false;
    LaunchResult lr;
    std::map<uint32_t, PlanTracking> tracking;
    try {
      lr = launch_race(lo);
      if (lr.ok && fs::exists(dir + "/race.replay"))
        tracking = plan_tracking_file(dir + "/race.replay", false, kLaneDeadZone, spec.shadow_iterations());
    } catch (const std::exception& e) {
      lr.ok = false;
      lr.error = e.what();
    }
    if (lr.ok) {
      rec.set_status("finished");
      *rec.mutable_results() = lr.results;
      for (const auto& m : race_metrics(lr.results, team_info(config, race), tracking)) *rec.add_teams() = m;
      break;
    }
    if (stop) break;
    errors += "attempt " + std::to_string(attempt) + ": " + lr.error + "\n";
    tlog().warn("{}: attempt {} failed: {}", race.id(), attempt, lr.error.substr(0, lr.error.find('\n')));
    // Keep this attempt's logs and partial results beside the retry.
    const std::string kept = dir + "/attempt-" + std::to_string(attempt);
    fs::remove_all(kept);
    fs::create_directories(kept);
    for (const char* name : {"logs", "race.replay", "results.json"})
      if (fs::exists(dir + "/" + name)) fs::rename(dir + "/" + name, kept + "/" + name);
    rec.set_status("failed");
    rec.set_error(errors);
    if (lr.results.karts_size() > 0) *rec.mutable_results() = lr.results;
  }
  rec.set_wall_time_s(std::chrono::duration<double>(Clock::now() - start).count());
  if (!stop) write_atomically(dir + "/result.json", sealed_json(rec));
  return rec;
}

namespace {

// The races of a local run, taken one at a time by the worker threads.
struct WorkQueue {
  const proto::Schedule& schedule;
  const std::vector<const proto::ScheduledRace*>& pending;
  const RunOptions& opt;
  std::atomic<bool>& stop;
  Progress& progress;
  std::atomic<size_t> next{0};
  std::atomic<int> running{0};
  std::atomic<uint32_t> retried{0};
  std::mutex error_mutex{};
  std::string fatal{};

  // Worker slot w: runs races until none is left or the run stops; an
  // exception stops the whole run and is kept for run_local to rethrow.
  void work(uint32_t w) {
    try {
      const auto& spec = schedule.spec();
      // Worker slot w prefers domain_base + w; the lock keeps it unique on this host.
      DomainLease lease(spec.domain_base(), spec.domain_span(), spec.domain_base() + w, opt.lock_dir);
      while (!stop) {
        const size_t i = next++;
        if (i >= pending.size()) break;
        ++running;
        const auto rec = run_race(schedule, *pending[i], lease.domain(), opt, stop);
        --running;
        if (stop) break;
        if (rec.attempts() > 1) ++retried;
        progress.report(rec, running);
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(error_mutex);
      fatal = e.what();
      stop = true;
    }
  }
};

}  // namespace

RunSummary run_local(const proto::Schedule& schedule, const RunOptions& opt) {
  const auto start = Clock::now();
  fs::create_directories(opt.out_dir);
  FolderLock folder_lock(opt.out_dir);
  std::atomic<bool> stop{false};
  const StopSignals signals(stop, kOnStop);
  end_leftovers(fs::absolute(opt.out_dir + "/races").lexically_normal().string());
  RunSummary summary;
  std::vector<const proto::ScheduledRace*> pending;
  for (const auto& race : schedule.races()) {
    if (is_done(schedule, opt.out_dir, race))
      ++summary.skipped;
    else
      pending.push_back(&race);
  }
  const auto& spec = schedule.spec();
  const int workers = std::max(1, std::min<int>(opt.workers > 0 ? opt.workers : static_cast<int>(spec.workers()),
                                                static_cast<int>(pending.size())));
  tlog().info("tournament {}: {} races scheduled, {} already done, {} to run with {} worker(s)", spec.name(),
              schedule.races_size(), summary.skipped, pending.size(), workers);
  Progress progress;
  progress.total = static_cast<uint32_t>(schedule.races_size());
  progress.finished = summary.skipped;
  WorkQueue queue{schedule, pending, opt, stop, progress};
  std::vector<std::thread> threads;
  for (int w = 0; w < workers; ++w) threads.emplace_back([&queue, w] { queue.work(static_cast<uint32_t>(w)); });
  for (auto& t : threads) t.join();
  if (!queue.fatal.empty()) throw std::runtime_error(queue.fatal);
  summary.ran = progress.ran;
  summary.retried = queue.retried;
  summary.interrupted = stop;
  if (!stop) aggregate_dir(schedule, opt.out_dir);
  return finish_summary(schedule, opt.out_dir, summary, start);
}

RunSummary run_task(const proto::Schedule& schedule, uint32_t task, const RunOptions& opt) {
  const auto start = Clock::now();
  std::atomic<bool> stop{false};
  const StopSignals signals(stop, kOnStop);
  const auto& spec = schedule.spec();
  const auto [begin, end] = task_range(task, spec.batch(), static_cast<uint32_t>(schedule.races_size()));
  if (begin >= end)
    throw std::runtime_error("task " + std::to_string(task) + " has no races (the schedule has " +
                             std::to_string(schedule.tasks()) + " tasks)");
  RunSummary summary;
  DomainLease lease(spec.domain_base(), spec.domain_span(), spec.domain_base() + task % spec.domain_span(),
                    opt.lock_dir);
  tlog().info("task {}: races {}..{} on DDS domain {}", task, begin, end - 1, lease.domain());
  for (uint32_t i = begin; i < end && !stop; ++i) {
    const auto& race = schedule.races(static_cast<int>(i));
    if (is_done(schedule, opt.out_dir, race)) {
      ++summary.skipped;
      continue;
    }
    const auto rec = run_race(schedule, race, lease.domain(), opt, stop);
    if (stop) break;
    ++summary.ran;
    summary.retried += rec.attempts() > 1;
    tlog().info("task {}: {} {} in {:.1f} s", task, race.id(), rec.status(), rec.wall_time_s());
  }
  summary.interrupted = stop;
  RunSummary s = finish_summary(schedule, opt.out_dir, summary, start);
  return s;
}

namespace {

// One finished record's team metrics again from its race.race and replay;
// false when there is no finished record of the race.
bool recompute_one(const proto::Schedule& schedule, const proto::ScheduledRace& race, const std::string& out_dir,
                   bool accept_damaged) {
  auto [path, rec, damage] = read_record(out_dir, race);
  if (!damage.empty()) on_damage(path, damage, accept_damaged);
  if (!rec || rec->race().id() != race.id() || rec->status() != "finished") return false;
  const std::string dir = race_dir(out_dir, race);
  const proto::RaceConfig config = load_race_config(dir + "/race.race");
  std::map<uint32_t, PlanTracking> tracking;
  if (fs::exists(dir + "/race.replay"))
    tracking =
        plan_tracking_file(dir + "/race.replay", accept_damaged, kLaneDeadZone, schedule.spec().shadow_iterations());
  rec->clear_teams();
  for (const auto& m : race_metrics(rec->results(), team_info(config, race), tracking)) *rec->add_teams() = m;
  write_atomically(path, sealed_json(*rec));
  return true;
}

// Every finished record's metrics again, on spec.workers threads (the shadow
// planner makes this CPU-bound). Races are taken in schedule order, so the
// error thrown is the one of the first damaged race, as in one thread.
void recompute_metrics(const proto::Schedule& schedule, const std::string& out_dir, bool accept_damaged) {
  const int races = schedule.races_size();
  std::atomic<int> next{0};
  std::atomic<uint32_t> n{0};
  std::atomic<bool> failed{false};
  std::vector<std::exception_ptr> errors(static_cast<size_t>(races));
  auto work = [&] {
    for (int i = next++; i < races && !failed; i = next++) {
      try {
        n += recompute_one(schedule, schedule.races(i), out_dir, accept_damaged);
      } catch (...) {
        errors[static_cast<size_t>(i)] = std::current_exception();
        failed = true;
      }
    }
  };
  const int threads = std::clamp(static_cast<int>(schedule.spec().workers()), 1, std::max(1, races));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  tlog().info("recomputed the metrics of {} races", n.load());
}

}  // namespace

proto::TournamentReport aggregate_dir(const proto::Schedule& schedule, const std::string& out_dir, bool recompute,
                                      bool accept_damaged) {
  if (recompute) recompute_metrics(schedule, out_dir, accept_damaged);
  const auto report = build_report(schedule, load_records(schedule, out_dir, accept_damaged));
  write_report(report, out_dir);
  return report;
}

}  // namespace pitwall::tournament
