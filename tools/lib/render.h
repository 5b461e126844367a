// Pictures of races: a replay drawn as SVG (track, lanes, checkpoints, each
// kart's trajectory, plans, collision and violation markers, results).
#pragma once

#include <string>
#include <vector>

namespace pitwall {

class Track;
class RacingLine;

struct RenderOptions {
  double width_px = 1200;       // drawing width; height follows the track
  int trajectory_every = 5;     // ticks between trajectory points
  bool plans = true;            // draw the planned waypoints
  bool accept_damaged = false;  // draw what a truncated or corrupt replay holds (warned)
};

// Throws std::runtime_error on an unreadable replay, DamagedFile on a
// damaged one unless options.accept_damaged.
std::string render_replay_svg(const std::string& replay_path, const RenderOptions& options);

// A track alone (pitwall-track --svg): surface, lanes, checkpoints (straight
// or curve for the lane-change rule), the direction of travel, the racing line
// when given, and a legend of a title and lines of notes.
struct TrackPictureOptions {
  double width_px = 1100;
  const RacingLine* line = nullptr;
  std::string title;
  std::vector<std::string> notes;
};
std::string render_track_svg(const Track& track, const TrackPictureOptions& options);

}  // namespace pitwall
