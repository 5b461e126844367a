// The track as the server publishes it on the track topic (proto/track_info.proto):
// geometry sampled for drawing and driving, checkpoints, lanes, the lane-change
// limit in force and the racing line, so that a client needs no file.
#pragma once

#include <optional>
#include <string>

#include "common/raceline.h"
#include "common/track.h"
#include "proto/config.pb.h"
#include "proto/track_info.pb.h"

namespace pitwall {

// Centre line and walls sampled about every kTrackInfoSpacing metres.
inline constexpr double kTrackInfoSpacing = 1.0;

// `line` may be null (the track has no racing line): racing_line stays empty.
proto::TrackInfo make_track_info(const Track& track, const proto::RaceConfig& config, const RacingLine* line);

// The racing line stored beside the track file (racing_line_path), when there
// is one and it was made for a track of this length; otherwise nullopt (a
// file that cannot be read or does not fit is logged as a warning).
std::optional<RacingLine> racing_line_beside(const std::string& track_path, const Track& track);

}  // namespace pitwall
