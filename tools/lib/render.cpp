#include "tools/lib/render.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <vector>

#include "common/config.h"
#include "common/raceline.h"
#include "common/replay.h"
#include "common/textproto.h"
#include "common/track.h"
#include "tools/lib/svg.h"

namespace pitwall {
namespace {

// Team hues; karts of a team get lighter shades of its hue.
const char* kTeamColours[][3] = {
    {"#1f5fbf", "#5b8fe0", "#9dbcf0"}, {"#c0392b", "#e5736a", "#f2aaa4"}, {"#1e8449", "#52be80", "#a2d9b5"},
    {"#b9770e", "#e0a43a", "#f0cf8c"}, {"#6c3483", "#a569bd", "#d2b4de"}, {"#117a8b", "#48c9b0", "#a3e4d7"},
};

struct Frame {
  double minx, maxy, scale, margin;
  double X(double x) const { return (x - minx) * scale + margin; }
  double Y(double y) const { return (maxy - y) * scale + margin; }
};

std::string fmt(double v) { return svg::num(v, 1); }
using svg::escape;

std::string path_of(const std::vector<Eigen::Vector2d>& pts, const Frame& f, bool closed) {
  std::string d;
  for (size_t i = 0; i < pts.size(); ++i) d += (i ? " L" : "M") + fmt(f.X(pts[i].x())) + "," + fmt(f.Y(pts[i].y()));
  if (closed) d += " Z";
  return d;
}

// What a replay holds for a picture.
struct Race {
  proto::RaceConfig config;
  proto::Track track_spec;
  std::map<uint32_t, std::vector<Eigen::Vector2d>> trails;  // every trajectory_every-th position
  std::vector<proto::Event> events;                         // collisions, lane changes, track limits
  std::map<uint32_t, std::vector<proto::Waypoint>> planned;
  proto::Results results;
  bool have_results = false;
};

void add_state(const proto::WorldState& st, const RenderOptions& opt, Race& race) {
  for (const auto& e : st.events())
    if (e.kind() == proto::Event::COLLISION || e.kind() == proto::Event::ILLEGAL_LANE_CHANGE ||
        e.kind() == proto::Event::TRACK_LIMIT)
      race.events.push_back(e);
  if (st.tick() % static_cast<uint64_t>(std::max(1, opt.trajectory_every)) != 0) return;
  for (const auto& k : st.karts())
    if (!k.finished() && !k.dnf()) race.trails[k.kart()].emplace_back(k.x(), k.y());
}

Race read_race(const std::string& replay_path, const RenderOptions& opt) {
  ReplayReader reader(replay_path);
  proto::ReplayRecord rec;
  if (!reader.next(rec) || !rec.has_header())
    throw std::runtime_error(replay_path + ": not a pitwall replay (no header)");
  Race race;
  parse_text(rec.header().config_text(), replay_path + " (config)", race.config);
  parse_text(rec.header().track_text(), replay_path + " (track)", race.track_spec);
  while (reader.next(rec)) {
    if (rec.has_state()) {
      add_state(rec.state(), opt, race);
    } else if (rec.has_plan() && opt.plans) {
      for (const auto& w : rec.plan().waypoints()) race.planned[rec.plan().kart()].push_back(w);
    } else if (rec.has_results()) {
      race.results = rec.results();
      race.have_results = true;
    }
  }
  if (reader.damaged()) on_damage(replay_path, reader.damage(), opt.accept_damaged);
  return race;
}

constexpr double kLegendWidth = 330;

// The frame: the outer extent of both walls, scaled to the drawing width
// less the legend; height: the drawing's height.
Frame frame_of(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right,
               const RenderOptions& opt, double& height) {
  double minx = 1e18, maxx = -1e18, miny = 1e18, maxy = -1e18;
  for (const auto* wall : {&left, &right})
    for (const auto& p : *wall) {
      minx = std::min(minx, p.x()), maxx = std::max(maxx, p.x());
      miny = std::min(miny, p.y()), maxy = std::max(maxy, p.y());
    }
  const double margin = 30;
  const double scale = (opt.width_px - kLegendWidth - 2 * margin) / std::max(1.0, maxx - minx);
  height = std::max(360.0, (maxy - miny) * scale + 2 * margin);
  return Frame{minx, maxy, scale, margin};
}

// Each kart's colour: its team's hue, lighter for each further kart of the team.
std::map<uint32_t, std::string> kart_colours(const proto::RaceConfig& config) {
  std::map<uint32_t, std::string> colour;
  std::map<uint32_t, int> team_seen;
  std::map<uint32_t, int> team_index;
  for (const auto& k : config.karts()) {
    if (!team_index.count(k.team())) {
      const int idx = static_cast<int>(team_index.size());
      team_index[k.team()] = idx;
    }
    const int t = team_index[k.team()] % 6;
    colour[k.id()] = kTeamColours[t][std::min(2, team_seen[k.team()]++)];
  }
  return colour;
}

void draw_checkpoints(std::ostream& svg, const Track& track, const Frame& f) {
  const double half = track.width() / 2.0;
  for (const auto& c : track.checkpoints()) {
    const Eigen::Vector2d a = track.point(c.s, half), b = track.point(c.s, -half);
    const bool start = c.index == 0;
    svg << "<line x1=\"" << fmt(f.X(a.x())) << "\" y1=\"" << fmt(f.Y(a.y())) << "\" x2=\"" << fmt(f.X(b.x()))
        << "\" y2=\"" << fmt(f.Y(b.y())) << "\" stroke=\""
        << (start ? "#111" : (c.type == SectionType::Straight ? "#7f8c8d" : "#e67e22")) << "\" stroke-width=\""
        << (start ? 3 : 1) << "\"/>\n";
    const Eigen::Vector2d label = track.point(c.s, half + 2.0);
    svg << "<text x=\"" << fmt(f.X(label.x())) << "\" y=\"" << fmt(f.Y(label.y()))
        << "\" font-size=\"9\" fill=\"#555\" text-anchor=\"middle\">" << c.index << "</text>\n";
  }
}

// Track surface (the left and right wall loops, even-odd fill), lanes,
// checkpoints and the direction of travel.
void draw_track(std::ostream& svg, const Track& track, const std::vector<Eigen::Vector2d>& left,
                const std::vector<Eigen::Vector2d>& right, const Frame& f) {
  svg << "<path d=\"" << path_of(left, f, true) << " " << path_of(right, f, true)
      << "\" fill=\"#d5d8dc\" fill-rule=\"evenodd\" stroke=\"#34495e\" stroke-width=\"2\"/>\n";
  for (int lane = 0; lane < track.num_lanes(); ++lane)
    svg << "<path d=\"" << path_of(track.polyline(track.lane_offset(lane), 1.0), f, true)
        << "\" fill=\"none\" stroke=\"#ffffff\" stroke-width=\"1\" stroke-dasharray=\"4 4\"/>\n";
  draw_checkpoints(svg, track, f);
  // Direction of travel: an arrow on the centre line just after the start.
  const Eigen::Vector2d a = track.point(track.wrap(-4.0), 0.0), b = track.point(4.0, 0.0);
  const Eigen::Vector2d d = (b - a).normalized(), n(-d.y(), d.x());
  const Eigen::Vector2d l = b - 2.5 * d + 1.5 * n, r = b - 2.5 * d - 1.5 * n;
  svg << "<path d=\"M" << fmt(f.X(a.x())) << "," << fmt(f.Y(a.y())) << " L" << fmt(f.X(b.x())) << "," << fmt(f.Y(b.y()))
      << " M" << fmt(f.X(l.x())) << "," << fmt(f.Y(l.y())) << " L" << fmt(f.X(b.x())) << "," << fmt(f.Y(b.y())) << " L"
      << fmt(f.X(r.x())) << "," << fmt(f.Y(r.y())) << "\" fill=\"none\" stroke=\"#111\" stroke-width=\"2\"/>\n";
}

// Trajectories (from the grid position), planned waypoints and event markers.
void draw_race(std::ostream& svg, const Race& race, std::map<uint32_t, std::string>& colour, const Frame& f) {
  for (const auto& [kart, pts] : race.trails) {
    svg << "<path d=\"" << path_of(pts, f, false) << "\" fill=\"none\" stroke=\"" << colour[kart]
        << "\" stroke-width=\"1.6\" stroke-opacity=\"0.85\"/>\n";
    if (!pts.empty())  // grid position
      svg << "<circle cx=\"" << fmt(f.X(pts.front().x())) << "\" cy=\"" << fmt(f.Y(pts.front().y()))
          << "\" r=\"4\" fill=\"" << colour[kart] << "\" stroke=\"#111\"/>\n";
  }
  for (const auto& [kart, wps] : race.planned)
    for (const auto& w : wps)
      svg << "<circle cx=\"" << fmt(f.X(w.x())) << "\" cy=\"" << fmt(f.Y(w.y())) << "\" r=\"1.8\" fill=\""
          << colour[kart] << "\" fill-opacity=\"0.35\"/>\n";
  for (const auto& e : race.events) {
    const double x = f.X(e.x()), y = f.Y(e.y());
    if (e.kind() == proto::Event::COLLISION)
      svg << "<g stroke=\"#c0392b\" stroke-width=\"2\"><line x1=\"" << fmt(x - 5) << "\" y1=\"" << fmt(y - 5)
          << "\" x2=\"" << fmt(x + 5) << "\" y2=\"" << fmt(y + 5) << "\"/><line x1=\"" << fmt(x - 5) << "\" y1=\""
          << fmt(y + 5) << "\" x2=\"" << fmt(x + 5) << "\" y2=\"" << fmt(y - 5) << "\"/></g>\n";
    else if (e.kind() == proto::Event::ILLEGAL_LANE_CHANGE)
      svg << "<polygon points=\"" << fmt(x) << "," << fmt(y - 6) << " " << fmt(x - 5) << "," << fmt(y + 4) << " "
          << fmt(x + 5) << "," << fmt(y + 4) << "\" fill=\"#f39c12\" stroke=\"#7e5109\"/>\n";
    else
      svg << "<rect x=\"" << fmt(x - 4) << "\" y=\"" << fmt(y - 4)
          << "\" width=\"8\" height=\"8\" fill=\"#8e44ad\"/>\n";
  }
}

// One legend row per kart (the results' order, or the grid's before any).
void draw_standings(std::ostream& svg, const Race& race, std::map<uint32_t, std::string>& colour, double lx,
                    double& ly) {
  std::vector<proto::KartResult> order(race.results.karts().begin(), race.results.karts().end());
  if (!race.have_results)
    for (const auto& k : race.config.karts()) {
      proto::KartResult kr;
      kr.set_kart(k.id());
      kr.set_team(k.team());
      kr.set_controller(k.controller());
      kr.set_name(kart_name(k));
      order.push_back(kr);
    }
  for (const auto& k : order) {
    svg << "<rect x=\"" << fmt(lx) << "\" y=\"" << fmt(ly - 9) << "\" width=\"14\" height=\"10\" fill=\""
        << colour[k.kart()] << "\"/>\n";
    std::string line = (k.finished() ? "P" + std::to_string(k.position()) : std::string("DNF")) + "  " + k.name() +
                       " (" + k.controller() + ", team " + std::to_string(k.team()) + ")";
    svg << "<text x=\"" << fmt(lx + 20) << "\" y=\"" << fmt(ly) << "\" font-size=\"12\">" << escape(line)
        << "</text>\n";
    ly += 14;
    char detail[160];
    std::snprintf(detail, sizeof detail, "%s  %.1f pts  collisions %u  lanes %u  walls %u",
                  k.finished() ? (fmt(k.finish_time()) + " s").c_str() : "-", k.points(), k.collisions_at_fault(),
                  k.illegal_lane_changes(), k.track_limits());
    svg << "<text x=\"" << fmt(lx + 20) << "\" y=\"" << fmt(ly) << "\" font-size=\"10\" fill=\"#555\">" << detail
        << "</text>\n";
    ly += 18;
  }
  if (race.have_results) {
    for (const auto& t : race.results.teams()) {
      svg << "<text x=\"" << fmt(lx) << "\" y=\"" << fmt(ly) << "\" font-size=\"12\" font-weight=\"bold\">team "
          << t.team() << ": " << fmt(t.points()) << " points</text>\n";
      ly += 16;
    }
  }
}

// The key of the markers.
void draw_key(std::ostream& svg, double lx, double ly) {
  svg << "<g font-size=\"10\"><line x1=\"" << fmt(lx) << "\" y1=\"" << fmt(ly - 4) << "\" x2=\"" << fmt(lx + 10)
      << "\" y2=\"" << fmt(ly + 4) << "\" stroke=\"#c0392b\" stroke-width=\"2\"/><text x=\"" << fmt(lx + 16)
      << "\" y=\"" << fmt(ly + 3) << "\">collision (at the kart at fault)</text>\n";
  ly += 16;
  svg << "<polygon points=\"" << fmt(lx + 5) << "," << fmt(ly - 5) << " " << fmt(lx) << "," << fmt(ly + 4) << " "
      << fmt(lx + 10) << "," << fmt(ly + 4) << "\" fill=\"#f39c12\"/><text x=\"" << fmt(lx + 16) << "\" y=\""
      << fmt(ly + 3) << "\">illegal lane change</text>\n";
  ly += 16;
  svg << "<rect x=\"" << fmt(lx + 1) << "\" y=\"" << fmt(ly - 4)
      << "\" width=\"8\" height=\"8\" fill=\"#8e44ad\"/><text x=\"" << fmt(lx + 16) << "\" y=\"" << fmt(ly + 3)
      << "\">wall contact (track limit)</text>\n";
  ly += 16;
  svg << "<line x1=\"" << fmt(lx) << "\" y1=\"" << fmt(ly) << "\" x2=\"" << fmt(lx + 10) << "\" y2=\"" << fmt(ly)
      << "\" stroke=\"#e67e22\"/><text x=\"" << fmt(lx + 16) << "\" y=\"" << fmt(ly + 3)
      << "\">curve checkpoint (grey: straight)</text></g>\n";
}

// Title, track line, standings and the key, right of the track.
void draw_legend(std::ostream& svg, const Race& race, const Track& track, std::map<uint32_t, std::string>& colour,
                 const RenderOptions& opt) {
  const double lx = opt.width_px - kLegendWidth + 10;
  double ly = 30;
  const std::string title = race.config.has_name() ? race.config.name() : track.name();
  svg << "<text x=\"" << fmt(lx) << "\" y=\"" << fmt(ly) << "\" font-size=\"16\" font-weight=\"bold\">" << escape(title)
      << "</text>\n";
  ly += 18;
  svg << "<text x=\"" << fmt(lx) << "\" y=\"" << fmt(ly) << "\" font-size=\"11\" fill=\"#555\">" << escape(track.name())
      << ", " << race.config.laps() << " laps, seed " << race.config.seed() << "</text>\n";
  ly += 22;
  draw_standings(svg, race, colour, lx, ly);
  draw_key(svg, lx, ly + 8);
}

}  // namespace

std::string render_replay_svg(const std::string& replay_path, const RenderOptions& opt) {
  const Race race = read_race(replay_path, opt);
  const Track track = Track::from_proto(race.track_spec);
  const double half = track.width() / 2.0;
  const auto left = track.polyline(half, 1.0), right = track.polyline(-half, 1.0);
  double height = 0;
  const Frame f = frame_of(left, right, opt, height);
  auto colour = kart_colours(race.config);

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(opt.width_px) << "\" height=\"" << fmt(height)
      << "\" viewBox=\"0 0 " << fmt(opt.width_px) << " " << fmt(height) << "\" font-family=\"sans-serif\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"#f4f6f0\"/>\n";
  draw_track(svg, track, left, right, f);
  draw_race(svg, race, colour, f);
  draw_legend(svg, race, track, colour, opt);
  svg << "</svg>\n";
  return svg.str();
}

std::string render_track_svg(const Track& track, const TrackPictureOptions& opt) {
  const double half = track.width() / 2.0;
  const auto left = track.polyline(half, 1.0), right = track.polyline(-half, 1.0);
  RenderOptions frame_opt;
  frame_opt.width_px = opt.width_px;
  double height = 0;
  const Frame f = frame_of(left, right, frame_opt, height);
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(opt.width_px) << "\" height=\"" << fmt(height)
      << "\" viewBox=\"0 0 " << fmt(opt.width_px) << " " << fmt(height) << "\" font-family=\"sans-serif\">\n";
  svg << "<rect width=\"100%\" height=\"100%\" fill=\"#f4f6f0\"/>\n";
  draw_track(svg, track, left, right, f);
  if (opt.line != nullptr && opt.line->size() > 0) {
    std::vector<Eigen::Vector2d> pts;
    for (const auto& st : opt.line->stations()) pts.emplace_back(st.x, st.y);
    svg << "<path d=\"" << path_of(pts, f, true) << "\" fill=\"none\" stroke=\"#c0392b\" stroke-width=\"1.5\"/>\n";
  }
  const double lx = opt.width_px - kLegendWidth + 10;
  double ly = 30;
  svg << "<text x=\"" << fmt(lx) << "\" y=\"" << fmt(ly) << "\" font-size=\"16\" font-weight=\"bold\">"
      << escape(opt.title.empty() ? track.name() : opt.title) << "</text>\n";
  ly += 20;
  for (const std::string& note : opt.notes) {
    svg << "<text x=\"" << fmt(lx) << "\" y=\"" << fmt(ly) << "\" font-size=\"11\" fill=\"#333\">" << escape(note)
        << "</text>\n";
    ly += 15;
  }
  svg << "<g font-size=\"10\"><line x1=\"" << fmt(lx) << "\" y1=\"" << fmt(ly + 8) << "\" x2=\"" << fmt(lx + 10)
      << "\" y2=\"" << fmt(ly + 8) << "\" stroke=\"#e67e22\"/><text x=\"" << fmt(lx + 16) << "\" y=\"" << fmt(ly + 11)
      << "\">curve checkpoint (grey: straight for the lane rule)</text>\n";
  if (opt.line != nullptr && opt.line->size() > 0)
    svg << "<line x1=\"" << fmt(lx) << "\" y1=\"" << fmt(ly + 24) << "\" x2=\"" << fmt(lx + 10) << "\" y2=\""
        << fmt(ly + 24) << "\" stroke=\"#c0392b\" stroke-width=\"1.5\"/><text x=\"" << fmt(lx + 16) << "\" y=\""
        << fmt(ly + 27) << "\">racing line</text>\n";
  svg << "</g></svg>\n";
  return svg.str();
}

}  // namespace pitwall
