// pitwall-generalise: the generalisation benchmark. Each controller alone on
// held-out generated tracks, on tracks of your own (--track) and on the
// complex track, in lockstep (real races:
// server + one agent over DDS, as pitwall-solo), over a few seeds; reports the
// finish rate, the lap time against the racing line's (its speed profile's
// lap time), the wall contacts and the illegal lane changes.
//
//   pitwall-generalise --out out/generalise                       # 10 tracks (seeds 9001-9010), 5 seeds, 3 laps
//   pitwall-generalise --out out/g --tracks 4 --seeds 1 --laps 1 --controllers fixed-lqng,e2e
//   pitwall-generalise --out out/g --param e2e:stuck_s=0          # a controller's parameter (reflex off)
//   pitwall-generalise --out out/mine --tracks 0 --complex "" --track a.track --track b.track
//
// Races run `--workers` at a time (worker i on DDS domain --domain + i); the
// report lists them in the same order whatever finishes first. A rerun into
// the same OUT resumes: a race whose folder holds results of the same config
// (domain aside) is read back, not raced again. The config does not name the
// policy files (the agents find them), so race new policies into a new OUT.
//
// The held-out tracks are pitwall-track --generate --seed 9001.. (seeds the
// training configs never use: docs/tracks.md), written with their racing lines
// to OUT/tracks/; so are the --track files (closed, as the loader reads them),
// each with the racing line beside it or, without one, optimised here.
// Writes OUT/report.md, OUT/results.csv and each race's folder under
// OUT/races/CONTROLLER/TRACK/seed-N, and a picture of every held-out and
// --track track, OUT/tracks/NAME.svg. Exit status 2 when a race failed to
// run (a binary that would not start, a server that failed), after the
// others have run; a DNF is a result, not a failure. SIGINT / SIGTERM end the
// races in progress (no server or agent outlives the run) and exit 130.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "common/cli.h"
#include "common/config.h"
#include "common/log.h"
#include "common/raceline.h"
#include "common/textproto.h"
#include "common/track.h"
#include "common/track_generator.h"
#include "tools/lib/launch.h"
#include "tools/lib/render.h"
#include "tools/lib/stop_signals.h"

using namespace pitwall;
namespace fs = std::filesystem;

namespace {

struct Bench {
  std::string out;
  std::vector<std::string> controllers{"mcts-rl", "mcts-lqng", "e2e", "fixed-rl", "fixed-lqng"};
  cli::ControllerParams params;  // controller -> key -> value
  uint64_t first_track = kFirstHeldOutSeed;
  int tracks = 10, seeds = 5, laps = 3, domain = 170, workers = 2;
  std::string length = "400:900", complex = "tracks/complex.track", log_level = "warn";
  std::vector<std::string> own;  // --track files
};

// The report's groups, in its order.
enum class Group { HeldOut, Own, Complex };
constexpr Group kGroups[] = {Group::HeldOut, Group::Own, Group::Complex};

std::string group_title(Group g) {
  switch (g) {
    case Group::HeldOut:
      return "Held-out generated tracks";
    case Group::Own:
      return "Tracks of your own (--track)";
    case Group::Complex:
      return "The complex track";
  }
  return "";
}

struct TrackEntry {
  std::string name, path;
  double line_lap = 0.0;  // the racing line's lap time, s
  Group group = Group::HeldOut;
  int line_illegal = 0;  // lane changes beyond L a lap of a kart on the racing line
};

struct Outcome {
  std::string controller, track;
  uint64_t seed = 0;
  bool ran = false, finished = false, earlier = false;  // earlier: read back from an earlier run
  double time = 0.0, lap = 0.0, ratio = 0.0, wear = 0.0;
  uint32_t walls = 0, checkpoints = 0, illegal = 0;  // illegal: lane changes beyond the limit
};

// Writes track `t` (closed form, after `comment`) with its racing line and
// picture to OUT/tracks/, and returns its entry.
TrackEntry write_track(const Bench& b, const Track& t, const RacingLine& line, const std::string& comment,
                       const std::string& title, Group group) {
  const std::string path = (fs::path(b.out) / "tracks" / (t.name() + ".track")).string();
  std::ofstream(path) << comment << to_text(t.spec());
  save_racing_line(line, racing_line_path(path));
  TrackPictureOptions pic;
  pic.line = &line;
  pic.title = title;
  std::ofstream((fs::path(b.out) / "tracks" / (t.name() + ".svg")).string()) << render_track_svg(t, pic);
  return {t.name(), path, line.lap_time(), group, illegal_changes_per_lap(t, line, t.lane_change_limit())};
}

// A --track file: its racing line beside it, else optimised here.
TrackEntry own_track(const Bench& b, const std::string& file) {
  const Track t = Track::load(file);
  const std::string beside = racing_line_path(file);
  const RacingLine line = fs::exists(beside) ? load_racing_line(beside) : optimise_racing_line(t);
  return write_track(b, t, line, "# " + file + ", closed by the loader (pitwall-generalise --track)\n",
                     t.name() + " (" + fs::path(file).filename().string() + ")", Group::Own);
}

// The held-out tracks (generated), the --track files (each with its racing
// line) and the complex track (unless --complex is empty).
std::vector<TrackEntry> make_tracks(const Bench& b) {
  GeneratorOptions g;
  const auto colon = b.length.find(':');
  g.min_length = std::stod(b.length.substr(0, colon));
  g.max_length = std::stod(b.length.substr(colon + 1));
  std::vector<TrackEntry> out;
  fs::create_directories(fs::path(b.out) / "tracks");
  for (int i = 0; i < b.tracks; ++i) {
    const uint64_t seed = b.first_track + static_cast<uint64_t>(i);
    const Track t = Track::from_proto(generate_track(seed, g));
    out.push_back(
        write_track(b, t, optimise_racing_line(t),
                    "# pitwall-track --generate --seed " + std::to_string(seed) + " --length " + b.length + "\n",
                    t.name() + " (held out, generator seed " + std::to_string(seed) + ")", Group::HeldOut));
  }
  for (const auto& file : b.own) out.push_back(own_track(b, file));
  if (!b.complex.empty()) {
    const Track complex = Track::load(b.complex);
    const RacingLine line = load_racing_line(racing_line_path(b.complex));
    out.push_back({complex.name(), b.complex, line.lap_time(), Group::Complex,
                   illegal_changes_per_lap(complex, line, complex.lane_change_limit())});
  }
  std::set<std::string> names;
  for (const auto& t : out)
    if (!names.insert(t.name).second) throw std::runtime_error("two tracks are named " + t.name + ": rename one");
  return out;
}

// The results of an earlier run of the same race in `dir` (same config, the
// DDS domain aside), if it finished cleanly.
std::optional<proto::Results> earlier_results(const proto::RaceConfig& config, const std::string& dir) {
  const fs::path race = fs::path(dir) / "race.race", results = fs::path(dir) / "results.json";
  if (!fs::exists(race) || !fs::exists(results)) return std::nullopt;
  try {
    proto::RaceConfig before = load_race_config(race.string()), now = config;
    before.mutable_transport()->clear_domain();
    now.mutable_transport()->clear_domain();
    if (before.SerializeAsString() != now.SerializeAsString()) return std::nullopt;
    proto::Results r = load_results_json(results.string());
    if (!r.error().empty() || r.karts_size() != 1) return std::nullopt;
    return r;
  } catch (const std::exception& e) {
    spdlog::warn("{}: racing it again ({})", dir, e.what());
    return std::nullopt;
  }
}

Outcome race_one(const Bench& b, const std::string& controller, const TrackEntry& t, uint64_t seed, int domain) {
  SoloRace r;
  r.controller = controller;
  if (b.params.count(controller)) r.params = b.params.at(controller);
  r.track = t.path;
  r.laps = b.laps;
  r.time_limit_s = 30.0 + 4.0 * b.laps * t.line_lap;
  r.seed = seed;
  r.domain = domain;
  Outcome o{controller, t.name, seed};
  const proto::RaceConfig c = solo_config(r, o.wear);
  const std::string dir = (fs::path(b.out) / "races" / controller / t.name / ("seed-" + std::to_string(seed))).string();
  proto::Results results;
  if (auto earlier = earlier_results(c, dir)) {
    results = std::move(*earlier);
    o.earlier = true;
  } else {
    LaunchResult res;
    try {  // a binary that cannot start fails this race, not the run (a worker thread)
      res = launch_in(c, dir, b.log_level);
    } catch (const std::exception& e) {
      res.error = e.what();
    }
    if (!res.ok || res.results.karts_size() != 1) {
      spdlog::error("{} on {} seed {}: {}", controller, t.name, seed, res.error.empty() ? "no result" : res.error);
      return o;
    }
    results = res.results;
  }
  const auto& k = results.karts(0);
  o.ran = true;
  o.finished = k.finished();
  o.time = k.finished() ? k.finish_time() : results.race_time();
  o.lap = o.time / b.laps;
  o.ratio = o.lap / t.line_lap;
  o.walls = k.track_limits();
  o.illegal = k.illegal_lane_changes();
  o.checkpoints = k.checkpoints();
  return o;
}

std::string num(double v, int d = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", d, v);
  return buf;
}

// Finish rate, lap time ratio (finished races), wall contacts and illegal
// lane changes per race of one controller on one group of tracks.
std::string summary_row(const std::vector<Outcome>& all, const std::string& controller, Group group,
                        const std::map<std::string, Group>& group_of) {
  int races = 0, finished = 0;
  double ratio = 0.0, ratio_min = 1e9, ratio_max = 0.0, walls = 0.0, illegal = 0.0;
  for (const Outcome& o : all) {
    if (o.controller != controller || group_of.at(o.track) != group || !o.ran) continue;
    ++races;
    walls += o.walls;
    illegal += o.illegal;
    if (!o.finished) continue;
    ++finished;
    ratio += o.ratio;
    ratio_min = std::min(ratio_min, o.ratio), ratio_max = std::max(ratio_max, o.ratio);
  }
  std::string row = "| " + controller + " | " + std::to_string(finished) + " of " + std::to_string(races) + " | ";
  row += finished ? num(ratio / finished) + " (" + num(ratio_min) + "-" + num(ratio_max) + ")" : std::string("-");
  if (races == 0) return row + " | - | - |\n";
  return row + " | " + num(walls / races, 1) + " | " + num(illegal / races) + " |\n";
}

// "10 held-out generated tracks, 3 tracks of your own and the complex track".
std::string title_of(const std::vector<TrackEntry>& tracks) {
  std::vector<std::string> parts;
  for (const Group g : kGroups) {
    const auto n = std::count_if(tracks.begin(), tracks.end(), [g](const TrackEntry& t) { return t.group == g; });
    if (n == 0) continue;
    const std::string noun = n == 1 ? " track" : " tracks";
    if (g == Group::HeldOut) parts.push_back(std::to_string(n) + " held-out generated" + noun);
    if (g == Group::Own) parts.push_back(std::to_string(n) + noun + " of your own");
    if (g == Group::Complex) parts.push_back("the complex track");
  }
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i == 0 ? "" : i + 1 == parts.size() ? " and " : ", ") + parts[i];
  return s;
}

std::string report(const Bench& b, const std::vector<TrackEntry>& tracks, const std::vector<Outcome>& all) {
  std::map<std::string, Group> group_of;
  for (const auto& t : tracks) group_of[t.name] = t.group;
  std::ostringstream md;
  md << "# Generalisation: each controller alone on " << title_of(tracks) << "\n\n"
     << b.laps << " laps, " << b.seeds << " seeds per track (the seed draws the initial tyre wear from U(0, 0.6) and "
     << "drives the planners), lockstep. Lap time: race time / laps (standing start) against the racing line's "
     << "speed-profile lap.\n\n";
  for (const Group g : kGroups) {
    if (std::none_of(tracks.begin(), tracks.end(), [g](const TrackEntry& t) { return t.group == g; })) continue;
    md << "## " << group_title(g) << "\n\n"
       << "| controller | finished | lap time / racing line (min-max) | wall contacts per race "
          "| illegal lane changes per race |\n|---|---:|---|---:|---:|\n";
    for (const auto& c : b.controllers) md << summary_row(all, c, g, group_of);
    md << "\n";
  }
  md << "## Tracks\n\n(The racing line's illegal lane changes: those of a kart that keeps to it, a lap; above 0 "
        "the track's lane-change limit cannot be kept on the line.)\n\n"
        "| track | racing-line lap (s) | the line's illegal lane changes a lap | picture |\n|---|---:|---:|---|\n";
  for (const auto& t : tracks)
    md << "| " << t.name << " | " << num(t.line_lap) << " | " << t.line_illegal << " | "
       << (t.group != Group::Complex ? "[" + t.name + ".svg](tracks/" + t.name + ".svg)" : std::string()) << " |\n";
  md << "\n## Races\n\n| controller | track | seed | wear | finished | time (s) | lap / line | checkpoints | walls | "
        "illegal lane changes |\n"
     << "|---|---|---:|---:|---|---:|---:|---:|---:|---:|\n";
  for (const Outcome& o : all)
    md << "| " << o.controller << " | " << o.track << " | " << o.seed << " | " << num(o.wear) << " | "
       << (o.ran ? (o.finished ? "yes" : "no") : "race failed") << " | " << num(o.time) << " | " << num(o.ratio)
       << " | " << o.checkpoints << " | " << o.walls << " | " << o.illegal << " |\n";
  return md.str();
}

void write_outputs(const Bench& b, const std::vector<TrackEntry>& tracks, const std::vector<Outcome>& done) {
  std::ofstream csv(fs::path(b.out) / "results.csv");
  csv << "controller,track,seed,wear,finished,time_s,lap_over_line,checkpoints,wall_contacts,illegal_lane_changes\n";
  for (const Outcome& o : done)
    csv << o.controller << "," << o.track << "," << o.seed << "," << num(o.wear) << "," << (o.finished ? 1 : 0) << ","
        << num(o.time) << "," << num(o.ratio, 3) << "," << o.checkpoints << "," << o.walls << "," << o.illegal << "\n";
  std::ofstream(fs::path(b.out) / "report.md") << report(b, tracks, done);
}

struct Job {
  std::string controller;
  const TrackEntry* track;
  uint64_t seed;
};

// Every (controller, track, seed) race, in report order.
std::vector<Job> schedule(const Bench& b, const std::vector<TrackEntry>& tracks) {
  std::vector<Job> jobs;
  for (const auto& c : b.controllers)
    for (const auto& t : tracks)
      for (int s = 1; s <= b.seeds; ++s) jobs.push_back({c, &t, static_cast<uint64_t>(s)});
  return jobs;
}

void log_outcome(size_t done, size_t total, const Outcome& o) {
  spdlog::info("[{}/{}] {} on {} seed {}: {} {:.2f} s (lap {:.2f} of line), {} wall contacts{}", done, total,
               o.controller, o.track, o.seed, o.ran ? (o.finished ? "finished" : "DNF") : "failed", o.time, o.ratio,
               o.walls, o.earlier ? " (earlier run)" : "");
}

// Every race of schedule(), `b.workers` at a time; the outputs are rewritten
// after each race with the races done so far, in schedule order. SIGINT or
// SIGTERM stops the run: the races in progress end and are not counted.
struct RunEnd {
  size_t failed = 0;  // races that failed to run
  bool stopped = false;
};
RunEnd run_all(const Bench& b, const std::vector<TrackEntry>& tracks) {
  const std::vector<Job> jobs = schedule(b, tracks);
  std::vector<std::optional<Outcome>> outcomes(jobs.size());
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  const StopSignals signals(stop, "the races in progress are abandoned");
  std::mutex m;
  size_t finished_races = 0;
  auto work = [&](int worker) {
    for (size_t i = next++; i < jobs.size() && !stop; i = next++) {
      const Outcome o = race_one(b, jobs[i].controller, *jobs[i].track, jobs[i].seed, b.domain + worker);
      if (stop) return;  // ended by the stop: no result
      const std::lock_guard lock(m);
      outcomes[i] = o;
      log_outcome(++finished_races, jobs.size(), o);
      std::vector<Outcome> done;
      for (const auto& d : outcomes)
        if (d) done.push_back(*d);
      write_outputs(b, tracks, done);
    }
  };
  {
    std::vector<std::jthread> pool;
    for (int w = 0; w < b.workers; ++w) pool.emplace_back(work, w);
  }
  RunEnd end;
  end.stopped = stop;
  for (const auto& o : outcomes) end.failed += o && !o->ran ? 1 : 0;
  return end;
}

}  // namespace

// A command-line main (options, then dispatch), exempt like the 80-line rule:
// NOLINTNEXTLINE(readability-function-cognitive-complexity)
int main(int argc, char** argv) try {
  CLI::App app{
      "pitwall-generalise: each controller alone on held-out generated tracks, your own and the complex track"};
  Bench b;
  std::string controllers;
  app.add_option("--out", b.out, "output folder")->required();
  app.add_option("--controllers", controllers, "comma-separated controllers (default: the paper's five)");
  pitwall::cli::add_controller_params(app, b.params);
  app.add_option("--first-track", b.first_track, "generator seed of the first held-out track");
  app.add_option("--tracks", b.tracks, "held-out tracks")->check(CLI::Range(0, 1000));
  app.add_option("--length", b.length, "their lap length range MIN:MAX, metres");
  app.add_option("--seeds", b.seeds, "races per controller and track")->check(CLI::Range(1, 1000));
  app.add_option("--laps", b.laps, "laps per race")->check(CLI::Range(1, 100));
  app.add_option("--track", b.own, "a track of your own (repeatable; its racing line beside it, else optimised)")
      ->check(CLI::ExistingFile);
  app.add_option("--complex", b.complex, "the complex track (its racing line beside it; \"\": none)");
  app.add_option("--workers", b.workers, "races at once (worker i on domain --domain + i)")->check(CLI::Range(1, 32));
  pitwall::cli::add_domain(app, b.domain, "DDS domain id of the races (the first worker's)");
  pitwall::cli::add_log_level(app, b.log_level, "log level of the children");
  CLI11_PARSE(app, argc, argv);
  init_logging("generalise", "info");
  if (!controllers.empty()) {
    b.controllers.clear();
    std::stringstream ss(controllers);
    for (std::string c; std::getline(ss, c, ',');) b.controllers.push_back(c);
  }
  const std::vector<TrackEntry> tracks = make_tracks(b);
  const RunEnd end = run_all(b, tracks);
  spdlog::info("wrote {}/report.md", b.out);
  if (end.stopped) {
    spdlog::warn("stopped; the same command again races the rest (it reads back the races done)");
    return 130;
  }
  if (end.failed > 0) {
    spdlog::error("{} races failed to run (each one's error above; logs in {}/races)", end.failed, b.out);
    return 2;
  }
  return 0;
} catch (const std::exception& e) {  // the options' set-up and the run
  spdlog::error("{}", e.what());
  return 1;
}
