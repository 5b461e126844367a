// pitwall-render --replay F --out F.svg: draws a race replay. A damaged
// replay is refused (exit 3) unless --accept-damaged.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <fstream>

#include "common/integrity.h"
#include "common/log.h"
#include "tools/lib/render.h"

int main(int argc, char** argv) try {
  CLI::App app{"pitwall renderer: replay to SVG"};
  std::string replay, out;
  pitwall::RenderOptions opt;
  bool no_plans = false;
  app.add_option("--replay", replay, "race.replay file")->required();
  app.add_option("--out", out, "SVG file to write")->required();
  app.add_option("--width", opt.width_px, "width in pixels");
  app.add_flag("--no-plans", no_plans, "do not draw planned waypoints");
  app.add_flag(pitwall::kAcceptDamagedFlag, opt.accept_damaged, pitwall::kAcceptDamagedHelp);
  CLI11_PARSE(app, argc, argv);
  opt.plans = !no_plans;
  pitwall::init_logging("render");
  const std::string svg = pitwall::render_replay_svg(replay, opt);
  std::ofstream f(out);
  f << svg;
  if (!f) throw std::runtime_error(out + ": cannot write");
  spdlog::info("wrote {}", out);
  return 0;
} catch (const std::exception& e) {  // the options' set-up and the run
  spdlog::error("{}", e.what());
  return pitwall::failure_exit(e);
}
