#include "common/json.h"
#include "tools/tournament/report.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>

#include "tools/tournament/schedule.h"
#include "tools/lib/svg.h"

namespace pitwall::tournament {
namespace {

using svg::escape;
using svg::num;

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

bool has_plan_metrics(const proto::ControllerRow& r) { return (r.planned() || r.shadow()) && r.plan_samples() > 0; }

// A plan column's cell: empty without plan metrics, marked * when against the shadow planner.
std::string plan_cell(const proto::ControllerRow& r, double v) {
  if (!has_plan_metrics(r)) return "";
  return num(v, 3) + (r.shadow() ? "*" : "");
}

std::string plan_source(const proto::ControllerRow& r) {
  if (!has_plan_metrics(r)) return "";
  return r.shadow() ? "shadow" : "plans";
}

}  // namespace

std::string markdown_table(const google::protobuf::RepeatedPtrField<proto::ControllerRow>& rows) {
  std::ostringstream o;
  o << "| controller | races | wins | ties | 1st places | points/race | collisions | lane changes | safety | lane dist "
       "(m) | vel diff (m/s) |\n";
  o << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const std::string label = r.team() == r.controller() ? r.team() : r.team() + " (" + r.controller() + ")";
    o << "| " << label << " | " << r.races() << " | " << r.wins() << " | " << r.ties() << " | " << r.first_places()
      << " | " << num(r.points_per_race(), 2) << " | " << num(r.collisions(), 3) << " | " << num(r.lane_changes(), 3)
      << " | " << num(r.safety(), 3) << " | " << plan_cell(r, r.lane_distance()) << " | "
      << plan_cell(r, r.velocity_difference()) << " |\n";
  }
  return o.str();
}

std::string head_to_head_markdown(const google::protobuf::RepeatedPtrField<proto::HeadToHead>& pairs,
                                  const google::protobuf::RepeatedPtrField<proto::ControllerRow>& rows) {
  std::vector<std::string> teams;
  auto add = [&](const std::string& t) {
    if (std::find(teams.begin(), teams.end(), t) == teams.end()) teams.push_back(t);
  };
  for (const auto& r : rows) add(r.team());
  for (const auto& h : pairs) {
    add(h.team_a());
    add(h.team_b());
  }
  // (row, column) -> "W-L-T" of the row team.
  std::map<std::pair<std::string, std::string>, std::string> cell;
  for (const auto& h : pairs) {
    const auto t = "-" + std::to_string(h.ties());
    cell[{h.team_a(), h.team_b()}] = std::to_string(h.wins_a()) + "-" + std::to_string(h.wins_b()) + t;
    cell[{h.team_b(), h.team_a()}] = std::to_string(h.wins_b()) + "-" + std::to_string(h.wins_a()) + t;
  }
  std::ostringstream o;
  o << "| row vs column (wins-losses-ties) |";
  for (const auto& t : teams) o << " " << t << " |";
  o << "\n|---|";
  for (size_t i = 0; i < teams.size(); ++i) o << "---:|";
  o << "\n";
  for (const auto& r : teams) {
    o << "| " << r << " |";
    for (const auto& c : teams) {
      const auto it = cell.find({r, c});
      o << " " << (it == cell.end() ? "" : it->second) << " |";
    }
    o << "\n";
  }
  return o.str();
}

std::string report_markdown(const proto::TournamentReport& report) {
  std::ostringstream o;
  o << "# " << report.name() << "\n\n";
  o << report.scheduled() << " scheduled, " << report.finished() << " finished, " << report.failed() << " failed, "
    << report.missing() << " missing; " << report.unclean() << " finished but not clean (not counted), "
    << report.retried() << " retried.\n\n";
  o << "Collisions (at fault), lane changes (illegal) and safety (their sum) are per kart per race; wins count races "
       "whose team "
       "had more team points than the other team (ties counted apart); 1st places count races won by one of the team's "
       "karts; "
       "lane dist and vel diff against the plans the team's agents publish, or, marked *, against the shadow planner's "
       "(teams without plans of their own: the hierarchical teams' MCTS planner run on the recorded states at the "
       "planner's rate with the race seed, "
    << report.shadow_iterations()
    << " iterations a plan). Head to head: a race is won by the team "
       "with more team points (the wins above), equal points are a tie.\n\n";
  o << "## All tracks\n\n" << markdown_table(report.overall()) << "\n";
  if (report.head_to_head_size())
    o << "Head to head, all tracks:\n\n" << head_to_head_markdown(report.head_to_head(), report.overall()) << "\n";
  for (const auto& t : report.tracks()) {
    o << "## " << t.track() << " (" << t.races() << " races)\n\n" << markdown_table(t.rows()) << "\n";
    if (t.head_to_head_size())
      o << "Head to head on " << t.track() << ":\n\n" << head_to_head_markdown(t.head_to_head(), t.rows()) << "\n";
    o << "![" << t.track() << "](chart-" << slug(t.track()) << ".svg)\n\n";
  }
  if (report.flagged_races_size()) {
    o << "## Flagged races\n\nLate controls (the guard for a hung agent ran out) or agents lost make a race not "
         "clean: it is not counted in the tables above. Retried races are counted when clean.\n\n";
    for (const auto& f : report.flagged_races()) o << "- " << f << "\n";
    o << "\n";
  }
  if (report.failed_races_size()) {
    o << "## Failed races\n\n";
    for (const auto& id : report.failed_races()) o << "- " << id << " (see races/" << id << "/)\n";
    o << "\n";
  }
  return o.str();
}

std::string report_csv(const proto::TournamentReport& report) {
  std::ostringstream o;
  o << "track,team,controller,races,wins,ties,losses,first_places,points_per_race,collisions,lane_changes,safety,lane_"
       "distance,"
       "velocity_difference,plan_samples,plan_source\n";
  auto rows = [&](const std::string& track, const google::protobuf::RepeatedPtrField<proto::ControllerRow>& rs) {
    for (const auto& r : rs)
      o << csv_field(track) << "," << csv_field(r.team()) << "," << csv_field(r.controller()) << "," << r.races() << ","
        << r.wins() << "," << r.ties() << "," << r.losses() << "," << r.first_places() << ","
        << num(r.points_per_race(), 4) << "," << num(r.collisions(), 4) << "," << num(r.lane_changes(), 4) << ","
        << num(r.safety(), 4) << "," << (has_plan_metrics(r) ? num(r.lane_distance(), 4) : "") << ","
        << (has_plan_metrics(r) ? num(r.velocity_difference(), 4) : "") << "," << r.plan_samples() << ","
        << plan_source(r) << "\n";
  };
  rows("all", report.overall());
  for (const auto& t : report.tracks()) rows(t.track(), t.rows());
  return o.str();
}

std::string report_json(const proto::TournamentReport& report) { return to_json(report, {.pretty = true}); }

proto::TournamentReport parse_report_json(const std::string& json) {
  proto::TournamentReport r;
  parse_json(json, r, "report JSON");
  return r;
}

namespace {

// A chart panel: a value per team, an optional value stacked on top (ties,
// lighter), and the decimals of its labels (0: whole-number ticks).
struct ChartPanel {
  const char* title;
  std::function<double(const proto::ControllerRow&)> value;
  std::function<double(const proto::ControllerRow&)> extra;
  int decimals;
};

// The chart's sizes, px: one bar per team in each panel.
struct ChartLayout {
  double bar = 34, gap = 14, top = 60, plot_h = 220, label_h = 110;
  double panel_w;
  explicit ChartLayout(int teams) : panel_w(teams * (bar + gap) + gap + 50) {}
};

// The panel's value axis: its top with headroom for the value labels.
double panel_max(const ChartPanel& panel, const google::protobuf::RepeatedPtrField<proto::ControllerRow>& rows) {
  double vmax = 0;
  for (const auto& r : rows) vmax = std::max(vmax, panel.value(r) + (panel.extra ? panel.extra(r) : 0.0));
  if (vmax <= 0) vmax = 1;
  return panel.decimals == 0 ? std::ceil(vmax * 1.05 / 4.0) * 4.0 : vmax * 1.12;
}

// Title, axes, four ticks and their grid lines.
void panel_axes(std::ostringstream& s, const ChartPanel& panel, const ChartLayout& l, double x0, double vmax) {
  const double y0 = l.top + l.plot_h;
  s << "<text x=\"" << num(x0, 1) << "\" y=\"" << num(l.top - 14, 1) << "\" font-size=\"13\">" << panel.title
    << "</text>\n";
  s << "<line x1=\"" << num(x0, 1) << "\" y1=\"" << num(l.top, 1) << "\" x2=\"" << num(x0, 1) << "\" y2=\""
    << num(y0, 1) << "\" stroke=\"#333\"/>\n";
  s << "<line x1=\"" << num(x0, 1) << "\" y1=\"" << num(y0, 1) << "\" x2=\"" << num(x0 + l.panel_w - 50, 1)
    << "\" y2=\"" << num(y0, 1) << "\" stroke=\"#333\"/>\n";
  for (int t = 0; t <= 4; ++t) {
    const double v = vmax * t / 4, y = y0 - l.plot_h * t / 4;
    s << "<text x=\"" << num(x0 - 4, 1) << "\" y=\"" << num(y + 4, 1) << "\" font-size=\"10\" text-anchor=\"end\">"
      << num(v, panel.decimals == 0 ? 0 : (vmax < 4 ? 2 : 1)) << "</text>\n";
    if (t)
      s << "<line x1=\"" << num(x0, 1) << "\" y1=\"" << num(y, 1) << "\" x2=\"" << num(x0 + l.panel_w - 50, 1)
        << "\" y2=\"" << num(y, 1) << "\" stroke=\"#ddd\"/>\n";
  }
}

// Team i's bar (its extra stacked on top), its value and its name.
void panel_bar(std::ostringstream& s, const ChartPanel& panel, const ChartLayout& l, const proto::ControllerRow& r,
               int i, double x0, double vmax) {
  static const char* colours[] = {"#1f5fbf", "#c0392b", "#1e8449", "#b9770e",
                                  "#6c3483", "#117a8b", "#7f8c8d", "#d35400"};
  const double y0 = l.top + l.plot_h;
  const double x = x0 + l.gap + i * (l.bar + l.gap), v = panel.value(r), h = l.plot_h * v / vmax;
  const char* c = colours[i % 8];
  s << "<rect x=\"" << num(x, 1) << "\" y=\"" << num(y0 - h, 1) << "\" width=\"" << num(l.bar, 1) << "\" height=\""
    << num(h, 1) << "\" fill=\"" << c << "\"><title>" << escape(r.team()) << ": " << num(v, panel.decimals)
    << "</title></rect>\n";
  double top_y = y0 - h;
  if (panel.extra && panel.extra(r) > 0) {
    const double e = l.plot_h * panel.extra(r) / vmax;
    s << "<rect x=\"" << num(x, 1) << "\" y=\"" << num(top_y - e, 1) << "\" width=\"" << num(l.bar, 1) << "\" height=\""
      << num(e, 1) << "\" fill=\"" << c << "\" fill-opacity=\"0.35\"/>\n";
    top_y -= e;
  }
  s << "<text x=\"" << num(x + l.bar / 2, 1) << "\" y=\"" << num(top_y - 4, 1)
    << "\" font-size=\"10\" text-anchor=\"middle\">" << num(v, panel.decimals) << "</text>\n";
  s << "<text transform=\"translate(" << num(x + l.bar / 2, 1) << "," << num(y0 + 10, 1)
    << ") rotate(45)\" font-size=\"11\">" << escape(r.team()) << "</text>\n";
}

}  // namespace

std::string track_chart_svg(const proto::TrackReport& track) {
  // Three panels side by side, one bar per team in each.
  const auto& rows = track.rows();
  const ChartLayout l(std::max(1, rows.size()));
  const double width = 3 * l.panel_w + 40, height = l.top + l.plot_h + l.label_h;
  const ChartPanel panels[] = {
      {"team points per race", [](const proto::ControllerRow& r) { return r.points_per_race(); }, nullptr, 2},
      {"wins (light: ties)", [](const proto::ControllerRow& r) { return static_cast<double>(r.wins()); },
       [](const proto::ControllerRow& r) { return static_cast<double>(r.ties()); }, 0},
      {"safety per kart per race", [](const proto::ControllerRow& r) { return r.safety(); }, nullptr, 3},
  };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num(width, 0) << "\" height=\"" << num(height, 0)
    << "\" viewBox=\"0 0 " << num(width, 0) << " " << num(height, 0) << "\" font-family=\"sans-serif\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  s << "<text x=\"20\" y=\"24\" font-size=\"16\" font-weight=\"bold\">" << escape(track.track()) << ": "
    << track.races() << " races</text>\n";
  for (int p = 0; p < 3; ++p) {
    const double x0 = 20 + p * l.panel_w + 40;
    const double vmax = panel_max(panels[p], rows);
    panel_axes(s, panels[p], l, x0, vmax);
    for (int i = 0; i < rows.size(); ++i) panel_bar(s, panels[p], l, rows[i], i, x0, vmax);
  }
  s << "</svg>\n";
  return s.str();
}

void write_atomically(const std::string& path, const std::string& text) {
  // Unique among writers on every host sharing the folder (pods all have pid 1).
  static std::atomic<unsigned> counter{0};
  char host[128] = {0};
  ::gethostname(host, sizeof host - 1);
  const std::string tmp = path + ".tmp." + host + "." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write " + tmp);
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("write failed: " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

void write_report(const proto::TournamentReport& report, const std::string& dir) {
  std::filesystem::create_directories(dir);
  write_atomically(dir + "/report.md", report_markdown(report));
  write_atomically(dir + "/report.csv", report_csv(report));
  write_atomically(dir + "/report.json", report_json(report));
  for (const auto& t : report.tracks())
    write_atomically(dir + "/chart-" + slug(t.track()) + ".svg", track_chart_svg(t));
}

}  // namespace pitwall::tournament
