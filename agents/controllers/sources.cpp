#include "agents/controllers/sources.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>

namespace pitwall {

const PartSpec kRacingLinePart{"reference",
                               "racing-line",
                               "the track's racing line: a file, the one beside the track, or optimised at start-up",
                               {{"raceline", "beside the track", "a .raceline file"}}};

RacingLine racing_line_for(ControllerContext& ctx, const std::string& who) {
  std::string path = ctx.params.text("raceline", "");
  if (path.empty()) {
    const std::string beside = racing_line_path(ctx.config.track());
    if (std::filesystem::exists(beside)) path = beside;
  }
  if (!path.empty()) {
    try {
      RacingLine line = load_racing_line(path);
      if (line.size() > 0 && std::abs(line.centre_length() - ctx.track.length()) > 1e-6 * ctx.track.length())
        throw ConfigError(who + ": racing line " + path + " is for a track of length " +
                          std::to_string(line.centre_length()) + ", not " + std::to_string(ctx.track.length()));
      return line;
    } catch (const std::runtime_error& e) {
      throw ConfigError(who + ": " + e.what());
    }
  }
  spdlog::info("{}: no racing line file for track {}; optimising one", who, ctx.track.name());
  RacingLineOptions ro;
  ro.kart_width = ctx.config.physics().width();
  ro.physics = ctx.config.physics();
  return optimise_racing_line(ctx.track, ro);
}

const PartSpec kTargetsPart{
    "targets",
    "targets",
    "where to be at each coming checkpoint: the plan, the racing line or the checkpoint centres",
    {{"min_lane_radius", "12 (plan), 0", "no target lane tighter than this in a corner, m (0: off; plan and line)"}}};

TargetSource make_targets(ControllerContext& ctx, TargetKind kind, const RacingLine& line) {
  double min_lane_radius = 0.0;
  if (kind != TargetKind::Checkpoints)
    min_lane_radius = ctx.params.number("min_lane_radius", kind == TargetKind::Plan ? 12.0 : 0.0);
  return TargetSource(kind, ctx.track, &line, ctx.config.physics().top_speed(), min_lane_radius);
}

}  // namespace pitwall
