// pitwall-solo: one controller alone on a track, over many seeds - can it
// finish? Each seed is a real race (server + one agent process over DDS,
// lockstep); the seed drives the race (and so the planners) and the kart's
// initial tyre wear, drawn from U(--wear-min, --wear-max), so that
// deterministic controllers meet different grip too.
//
//   pitwall-solo --controller fixed-rl --track tracks/complex.track --laps 3 --seeds 20 --out out/solo/fixed-rl
//
// Prints one line per seed and "finished k of n"; writes OUT/solo.md and
// each race's folder (results.json, race.svg, logs).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/cli.h"
#include "common/log.h"
#include "proto/config.pb.h"
#include "tools/lib/launch.h"

using namespace pitwall;
namespace fs = std::filesystem;

int main(int argc, char** argv) try {
  CLI::App app{"pitwall-solo: a controller alone on a track, over many seeds"};
  std::string controller, track, out = "out/solo", log_level = "warn";
  std::vector<std::string> params;
  int laps = 3, seeds = 20, first_seed = 1, domain = 160;
  double time_limit = 150.0, wear_min = 0.0, wear_max = 0.6;
  app.add_option("--controller", controller, "controller name")->required();
  app.add_option("--param", params, "controller parameter key=value (repeatable)");
  app.add_option("--track", track, "track file")->required();
  app.add_option("--laps", laps, "laps");
  app.add_option("--time-limit", time_limit, "race time limit, s");
  app.add_option("--seeds", seeds, "number of seeds");
  app.add_option("--first-seed", first_seed, "first seed");
  app.add_option("--wear-min", wear_min, "initial tyre wear range, low");
  app.add_option("--wear-max", wear_max, "initial tyre wear range, high");
  pitwall::cli::add_domain(app, domain, "DDS domain id of the races");
  app.add_option("--out", out, "output folder");
  pitwall::cli::add_log_level(app, log_level, "log level of the children");
  CLI11_PARSE(app, argc, argv);
  init_logging("solo", "info");
  fs::create_directories(out);
  int finished = 0;
  std::ostringstream md;
  std::string param_args;
  for (const auto& kv : params) param_args += " --param " + kv;
  md << "# " << controller << " alone on " << fs::path(track).stem().string() << ", " << laps << " laps, " << seeds
     << " seeds\n\n"
     << "Command: `pitwall-solo --controller " << controller << param_args << " --track " << track << " --laps " << laps
     << " --seeds " << seeds << "`\n\nInitial tyre wear drawn from U(" << wear_min << ", " << wear_max
     << ") with the seed.\n\n| seed | initial wear | finished | time (s) | checkpoints | wall contacts "
        "|\n|---|---|---|---|---|---|\n";
  SoloRace race{.controller = controller,
                .params = {},
                .track = track,
                .laps = laps,
                .time_limit_s = time_limit,
                .seed = 1,  // each race's below
                .domain = domain,
                .wear_min = wear_min,
                .wear_max = wear_max};
  for (const auto& kv : params) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      spdlog::error("--param {}: expected key=value", kv);
      return 2;
    }
    race.params[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  for (int s = first_seed; s < first_seed + seeds; ++s) {
    race.seed = static_cast<uint64_t>(s);
    double wear = 0.0;
    const proto::RaceConfig c = solo_config(race, wear);
    const std::string dir = (fs::path(out) / ("seed-" + std::to_string(s))).string();
    const LaunchResult r = launch_in(c, dir, log_level);
    if (!r.ok || r.results.karts_size() != 1) {
      spdlog::error("seed {}: {}", s, r.error.empty() ? "no result" : r.error);
      char w[32];
      std::snprintf(w, sizeof w, "%.2f", wear);
      md << "| " << s << " | " << w << " | race failed: " << r.error << " | | | |\n";
      continue;
    }
    const auto& kr = r.results.karts(0);
    finished += kr.finished() ? 1 : 0;
    spdlog::info("seed {:2} wear {:.2f}: {} {:.2f} s, {} checkpoints, {} wall contacts", s, wear,
                 kr.finished() ? "finished" : "DNF     ", kr.finished() ? kr.finish_time() : r.results.race_time(),
                 kr.checkpoints(), kr.track_limits());
    char line[256];
    std::snprintf(line, sizeof line, "| %d | %.2f | %s | %.2f | %u | %u |\n", s, wear, kr.finished() ? "yes" : "no",
                  kr.finished() ? kr.finish_time() : r.results.race_time(), kr.checkpoints(), kr.track_limits());
    md << line;
  }
  md << "\n**Finished " << finished << " of " << seeds << ".**\n";
  std::ofstream(fs::path(out) / "solo.md") << md.str();
  spdlog::info("{}: finished {} of {} ({}/solo.md)", controller, finished, seeds, out);
  return finished == seeds ? 0 : 1;
} catch (const std::exception& e) {
  spdlog::error("{}", e.what());
  return 1;
}
