// pitwall-raceline --track F [--out F.raceline]: computes the minimum-curvature
// racing line of a track and its speed profile (common/raceline.h) and writes
// it beside the track (tracks/<name>.raceline by default).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/log.h"
#include "common/raceline.h"

int main(int argc, char** argv) try {
  CLI::App app{"pitwall racing line: minimum-curvature line + speed profile"};
  std::string track_path, out;
  pitwall::RacingLineOptions opt;
  app.add_option("--track", track_path, "track file")->required();
  app.add_option("--out", out, "racing line file (default: beside the track, .raceline)");
  app.add_option("--spacing", opt.spacing, "centre-line metres between stations");
  app.add_option("--margin", opt.margin, "metres between the kart's side and the wall");
  app.add_option("--kart-width", opt.kart_width, "kart width, metres");
  app.add_option("--iterations", opt.iterations, "outer re-linearisations");
  app.add_option("--wear", opt.wear, "tyre wear of the speed profile");
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("raceline");
  const pitwall::Track track = pitwall::Track::load(track_path);
  const pitwall::RacingLine line = pitwall::optimise_racing_line(track, opt);
  if (out.empty()) out = pitwall::racing_line_path(track_path);
  pitwall::save_racing_line(line, out);
  double max_off = 0.0;
  for (const auto& s : line.stations()) max_off = std::max(max_off, std::abs(s.offset));
  spdlog::info(
      "{}: {} stations, bound {:.2f} m (max |offset| {:.3f}), line {:.1f} m vs centre {:.1f} m, "
      "profile lap {:.2f} s vs centre {:.2f} s, {} iterations -> {}",
      track.name(), line.size(), line.bound(), max_off, line.length(), track.length(), line.lap_time(),
      line.info().centre_lap_time(), line.info().iterations(), out);
  if (const std::string note = pitwall::lane_limit_note(track, line); !note.empty())
    spdlog::info("{}: {}", track.name(), note);
  return 0;
} catch (const std::exception& e) {
  spdlog::error("{}", e.what());
  return 1;
}
