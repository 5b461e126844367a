// pitwall-track: checks a track file, closes it (solved straights, centre
// points), prints its length, checkpoints and sections, writes the closed
// file, its racing line and an SVG picture; or generates circuits.
//
//   pitwall-track tracks/complex.track --svg out/complex.svg
//   pitwall-track my.track --out my-closed.track --raceline
//   pitwall-track --generate --seed 7 --length 400:900 --out out/gen-7.track --svg out/gen-7.svg
//   pitwall-track --generate --seed 1000 --count 10 --out out/heldout/   (gen-1000.track ... gen-1009.track)
//
// Exit status: 0 done, 1 the track is refused (the message names the place), 2 usage.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/log.h"
#include "common/raceline.h"
#include "common/textproto.h"
#include "common/track.h"
#include "common/track_generator.h"
#include "tools/lib/render.h"
#include "tools/track/describe.h"

using namespace pitwall;
namespace fs = std::filesystem;

namespace {

struct Outputs {
  std::string track, svg;
  bool raceline = false;
  std::string header;  // comment lines written above the closed spec
};

void write_text(const std::string& path, const std::string& text) {
  if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

// Racing line, closed file and picture of one track, as asked.
void write_outputs(const Track& track, const Outputs& o) {
  std::optional<RacingLine> line;
  if (o.raceline) {
    if (o.track.empty()) throw std::runtime_error("--raceline needs --out (the line is written beside it)");
    line = optimise_racing_line(track);
  }
  if (!o.track.empty()) {
    write_text(o.track, o.header + to_text(track.spec()));
    std::printf("wrote %s\n", o.track.c_str());
  }
  if (line) {
    save_racing_line(*line, racing_line_path(o.track));
    std::printf("wrote %s (racing line %.1f m, profile lap %.2f s)\n", racing_line_path(o.track).c_str(),
                line->length(), line->lap_time());
    if (const std::string note = lane_limit_note(track, *line); !note.empty()) std::printf("%s\n", note.c_str());
  }
  if (!o.svg.empty()) {
    TrackPictureOptions pic;
    pic.line = line ? &*line : nullptr;
    char note[160];
    std::snprintf(note, sizeof note, "%.1f m, %d checkpoints, width %.0f m", track.length(), track.num_checkpoints(),
                  track.width());
    pic.notes.push_back(note);
    int straight = 0, curve = 0;
    for (const RuleSection& r : rule_sections(track)) (r.straight ? straight : curve)++;
    std::snprintf(note, sizeof note, "%d straight and %d curve sections (lane rule)", straight, curve);
    pic.notes.push_back(note);
    if (line) {
      std::snprintf(note, sizeof note, "racing line %.1f m, %.2f s a lap", line->length(), line->lap_time());
      pic.notes.push_back(note);
    }
    write_text(o.svg, render_track_svg(track, pic));
    std::printf("wrote %s\n", o.svg.c_str());
  }
}

bool parse_range(const std::string& text, GeneratorOptions& g) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) return false;
  try {
    g.min_length = std::stod(text.substr(0, colon));
    g.max_length = std::stod(text.substr(colon + 1));
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) try {
  CLI::App app{"pitwall-track: check, close, describe and draw a track; generate circuits"};
  std::string file, length = "400:900";
  Outputs o;
  bool generate = false, quiet = false;
  uint64_t seed = 1;
  int count = 1;
  app.add_option("file", file, "track file to check (not with --generate)");
  app.add_option("--out", o.track, "write the closed track here (--generate --count > 1: a folder)");
  app.add_option("--svg", o.svg, "draw the track as SVG here (--count > 1: a folder)");
  app.add_flag("--raceline", o.raceline, "compute the racing line, written beside --out (.raceline)");
  app.add_flag("--generate", generate, "generate a circuit instead of reading one (writes its racing line)");
  app.add_option("--seed", seed, "generator seed (first of --count)");
  app.add_option("--count", count, "generate this many, seeds seed .. seed + count - 1")->check(CLI::Range(1, 100000));
  app.add_option("--length", length, "generated lap length range MIN:MAX, metres");
  app.add_flag("--quiet", quiet, "print only the summary line");
  CLI11_PARSE(app, argc, argv);
  init_logging("track", "warn");
  GeneratorOptions g;
  if (generate == !file.empty() || !parse_range(length, g)) {
    std::fprintf(stderr, "give a track file or --generate (with --length MIN:MAX)\n%s", app.help().c_str());
    return 2;
  }
  try {
    if (!generate) {
      const Track track = Track::load(file);
      const std::string text = describe(track);
      std::fputs(quiet ? text.substr(0, text.find('\n') + 1).c_str() : text.c_str(), stdout);
      o.header = "# closed by pitwall-track from " + file + "\n";
      write_outputs(track, o);
      return 0;
    }
    for (int i = 0; i < count; ++i) {
      const uint64_t s = seed + static_cast<uint64_t>(i);
      const Track track = Track::from_proto(generate_track(s, g));
      Outputs each = o;
      each.raceline = !o.track.empty();
      if (count > 1) {
        if (!o.track.empty()) each.track = (fs::path(o.track) / (track.name() + ".track")).string();
        if (!o.svg.empty()) each.svg = (fs::path(o.svg) / (track.name() + ".svg")).string();
      }
      each.header =
          "# generated by pitwall-track --generate --seed " + std::to_string(s) + " --length " + length + "\n";
      const std::string text = describe(track);
      std::fputs(quiet || count > 1 ? text.substr(0, text.find('\n') + 1).c_str() : text.c_str(), stdout);
      write_outputs(track, each);
    }
    return 0;
  } catch (const TrackError& e) {
    std::fprintf(stderr, "refused: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
} catch (const std::exception& e) {  // the options' set-up
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
