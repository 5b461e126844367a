#include "agents/controllers/racing_line_param.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>

namespace pitwall {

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

}  // namespace pitwall
