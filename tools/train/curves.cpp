#include "common/json.h"
#include "tools/train/curves.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "tools/lib/svg.h"

namespace pitwall::train {

std::vector<proto::TrainRecord> read_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<proto::TrainRecord> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    proto::TrainRecord r;
    parse_json(line, r, path + ":" + std::to_string(n) + ": not a training record");
    out.push_back(r);
  }
  return out;
}

std::string run_name(const std::string& log_path) {
  const std::filesystem::path p(log_path);
  return p.filename() == "log.jsonl" ? p.parent_path().filename().string() : p.stem().string();
}

namespace {

struct Panel {
  const char* title;
  std::function<double(const proto::TrainRecord&)> value;
};

const std::vector<Panel>& panels() {
  static const std::vector<Panel> all{
      {"mean episode reward", [](const proto::TrainRecord& r) { return r.mean_return(); }},
      {"mean episode length (decisions)", [](const proto::TrainRecord& r) { return r.mean_length(); }},
      {"value loss", [](const proto::TrainRecord& r) { return r.value_loss(); }},
      {"learners finishing", [](const proto::TrainRecord& r) { return r.finish_rate(); }},
      {"checkpoints per episode", [](const proto::TrainRecord& r) { return r.checkpoints(); }},
      {"collisions at fault per episode", [](const proto::TrainRecord& r) { return r.collisions(); }},
      {"wall contacts per episode", [](const proto::TrainRecord& r) { return r.track_limits(); }}};
  return all;
}

constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                    "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"};
constexpr size_t kNumColours = sizeof kColours / sizeof kColours[0];
constexpr int kLegendPerRow = 5;
constexpr int W = 460, H = 260, kCols = 2;

// The panel's value range over every run, never empty.
std::pair<double, double> value_range(const std::vector<Run>& runs, const Panel& panel) {
  double lo = 1e300, hi = -1e300;
  for (const auto& run : runs)
    for (const auto& r : run.records) {
      const double v = panel.value(r);
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  if (lo > hi) lo = 0, hi = 1;
  if (hi - lo < 1e-9) hi = lo + 1;
  return {lo, hi};
}

// Panel number p: its title, frame, axis labels and one line per run.
void draw_panel(std::ostream& o, const std::vector<Run>& runs, size_t p, double max_steps) {
  const Panel& panel = panels()[p];
  const int x0 = static_cast<int>(p % kCols) * W + 60, y0 = static_cast<int>(p / kCols) * H + 30;
  const int w = W - 90, h = H - 70;
  const auto [lo, hi] = value_range(runs, panel);
  o << "<text x=\"" << x0 << "\" y=\"" << y0 - 8 << "\" font-weight=\"bold\">" << svg::escape(panel.title)
    << "</text>\n";
  o << "<rect x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << w << "\" height=\"" << h
    << "\" fill=\"none\" stroke=\"#999\"/>\n";
  for (int k = 0; k <= 4; ++k) {
    const double v = lo + (hi - lo) * k / 4.0;
    const double y = y0 + h - h * k / 4.0;
    o << "<text x=\"" << x0 - 4 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">"
      << svg::num(v, std::abs(hi - lo) < 10 ? 2 : 0) << "</text>\n";
    const double s = max_steps * k / 4.0;
    o << "<text x=\"" << x0 + w * k / 4.0 << "\" y=\"" << y0 + h + 16 << "\" text-anchor=\"middle\">"
      << svg::num(s / 1e6, 2) << "M</text>\n";
  }
  for (size_t r = 0; r < runs.size(); ++r) {
    o << "<polyline fill=\"none\" stroke=\"" << kColours[r % kNumColours] << "\" stroke-width=\"1.5\" points=\"";
    for (const auto& rec : runs[r].records) {
      const double v = panel.value(rec);
      if (!std::isfinite(v)) continue;
      o << svg::num(x0 + w * static_cast<double>(rec.steps()) / max_steps) << ','
        << svg::num(y0 + h - h * (v - lo) / (hi - lo)) << ' ';
    }
    o << "\"/>\n";
  }
}

}  // namespace

std::string curves_svg(const std::vector<Run>& runs) {
  const int rows = static_cast<int>(panels().size() + kCols - 1) / kCols;
  const int legend_rows = std::max(1, static_cast<int>(runs.size() + kLegendPerRow - 1) / kLegendPerRow);
  const int legend_y = H * rows + 30, footer = legend_y + 18 * legend_rows + 4;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W * kCols << "\" height=\"" << footer + 10
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  double max_steps = 1;
  for (const auto& run : runs)
    for (const auto& r : run.records) max_steps = std::max(max_steps, static_cast<double>(r.steps()));
  for (size_t p = 0; p < panels().size(); ++p) draw_panel(o, runs, p, max_steps);
  for (size_t r = 0; r < runs.size(); ++r)
    o << "<text x=\"" << 60 + 170 * static_cast<int>(r % kLegendPerRow) << "\" y=\""
      << legend_y + 18 * static_cast<int>(r / kLegendPerRow) << "\" fill=\"" << kColours[r % kNumColours] << "\">"
      << svg::escape(runs[r].name) << "</text>\n";
  o << "<text x=\"" << W * kCols - 10 << "\" y=\"" << footer
    << "\" text-anchor=\"end\" fill=\"#666\">x: learner decisions</text>\n";
  o << "</svg>\n";
  return o.str();
}

}  // namespace pitwall::train
