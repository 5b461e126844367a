#include "common/track_info.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <filesystem>

#include "common/rules.h"

namespace pitwall {
namespace {

void add_points(const std::vector<Eigen::Vector2d>& points, google::protobuf::RepeatedPtrField<proto::Point>* out) {
  out->Reserve(static_cast<int>(points.size()));
  for (const auto& p : points) {
    auto* q = out->Add();
    q->set_x(p.x());
    q->set_y(p.y());
  }
}

void add_checkpoint(const Checkpoint& c, proto::TrackCheckpoint* out) {
  out->set_index(static_cast<uint32_t>(c.index));
  out->set_s(c.s);
  out->set_x(c.centre.x());
  out->set_y(c.centre.y());
  out->set_heading(std::atan2(c.tangent.y(), c.tangent.x()));
  out->set_straight(c.type == SectionType::Straight);
  out->set_length(c.length);
  out->set_radius(c.radius);
  out->set_angle(c.angle);
  for (double r : c.lane_radius) out->add_lane_radius(r);
}

}  // namespace

proto::TrackInfo make_track_info(const Track& track, const proto::RaceConfig& config, const RacingLine* line) {
  proto::TrackInfo info;
  *info.mutable_spec() = track.spec();
  info.set_length(track.length());
  info.set_width(track.width());
  for (double o : track.lane_offsets()) info.add_lane_offsets(o);
  info.set_lane_change_limit(static_cast<uint32_t>(lane_change_limit(track, config)));
  for (const auto& c : track.checkpoints()) add_checkpoint(c, info.add_checkpoints());
  add_points(track.polyline(0.0, kTrackInfoSpacing), info.mutable_centre());
  add_points(track.polyline(track.width() / 2, kTrackInfoSpacing), info.mutable_left_wall());
  add_points(track.polyline(-track.width() / 2, kTrackInfoSpacing), info.mutable_right_wall());
  if (line != nullptr && line->size() > 0) *info.mutable_racing_line() = line->to_proto();
  return info;
}

std::optional<RacingLine> racing_line_beside(const std::string& track_path, const Track& track) {
  const std::string path = racing_line_path(track_path);
  if (!std::filesystem::exists(path)) return std::nullopt;
  try {
    RacingLine line = load_racing_line(path);
    if (std::abs(line.centre_length() - track.length()) <= 1e-6 * track.length()) return line;
    spdlog::warn("racing line {} is for a track of length {}, not {}: not published", path, line.centre_length(),
                 track.length());
  } catch (const std::runtime_error& e) {
    spdlog::warn("racing line not published: {}", e.what());
  }
  return std::nullopt;
}

}  // namespace pitwall
