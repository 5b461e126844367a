// pitwall-view: watch a race live (or a replay) in a web browser, and drive
// human karts from the page.
//   pitwall-view --config F [--drive K ... | --drive-humans] [--port P]
//   pitwall-view --replay F [--port P] [--accept-damaged]
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <thread>

#include "common/cli.h"
#include "common/config.h"
#include "common/integrity.h"
#include "common/log.h"
#include "common/scheduling.h"
#include "tools/view/http.h"
#include "tools/view/live.h"
#include "tools/view/replay_frames.h"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// The page's folder: --web, else web/ beside this program.
std::string find_web_dir(const std::string& given) {
  if (!given.empty()) return given;
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "web").string();
}

std::vector<uint32_t> human_karts(const pitwall::proto::RaceConfig& config) {
  std::vector<uint32_t> ids;
  for (const auto& k : config.karts())
    if (k.controller() == pitwall::kHumanController) ids.push_back(k.id());
  return ids;
}

// Serves until a signal or, live with --linger, that many seconds after the
// results; after 3 s a live view publishes its own track if the server's
// has not arrived.
void serve_until_stopped(std::optional<pitwall::view::LiveView>& live, double linger_s) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<std::chrono::steady_clock::time_point> results_at;
  bool fallback_done = false;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const auto now = std::chrono::steady_clock::now();
    if (!live) continue;
    if (!fallback_done && now - start > std::chrono::seconds(3)) {
      live->track_fallback();
      fallback_done = true;
    }
    if (live->results_seen() && !results_at) results_at = now;
    if (linger_s >= 0 && results_at && now - *results_at > std::chrono::duration<double>(linger_s)) break;
  }
}

}  // namespace

int main(int argc, char** argv) try {
  CLI::App app{"pitwall live view: a spectator (and human driver) web page for a race or a replay"};
  std::string config_path, replay_path, level = "info";
  std::vector<uint32_t> drive;
  bool drive_humans = false, accept_damaged = false;
  int domain = -1;
  double linger_s = -1.0;
  std::string priority;
  pitwall::view::HttpOptions http;
  auto* cfg = app.add_option("--config", config_path, "race config to watch (live)");
  auto* rep = app.add_option("--replay", replay_path, "replay file to play instead")->excludes(cfg);
  app.add_flag(pitwall::kAcceptDamagedFlag, accept_damaged, pitwall::kAcceptDamagedHelp)->needs(rep);
  app.add_option("--drive", drive, "kart id driven from the page (repeatable; real-time races)")->needs(cfg);
  app.add_flag("--drive-humans", drive_humans, "drive every kart whose controller is 'human'")->needs(cfg);
  pitwall::cli::add_domain(app, domain);
  app.add_option("--host", http.host, "address to listen on (default 127.0.0.1)");
  app.add_option("--port", http.port, "HTTP port (0: any free one)")->check(CLI::Range(0, 65535));
  app.add_option("--web", http.web_dir, "folder of the page (default: web/ beside this program)");
  app.add_option("--linger", linger_s, "live: exit this many seconds after the results (default: never)");
  app.add_option("--priority", priority,
                 "low: nice 19, a spectator never takes CPU from the race; normal (default when driving)")
      ->check(CLI::IsMember({"low", "normal"}));
  pitwall::cli::add_log_level(app, level);
  CLI11_PARSE(app, argc, argv);
  pitwall::init_logging("view", level);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!*cfg && !*rep) throw pitwall::ConfigError("--config (live) or --replay is required");
  http.web_dir = find_web_dir(http.web_dir);
  const bool driving = drive_humans || !drive.empty();
  if (priority == "low" || (priority.empty() && !driving)) pitwall::sched::yield_to_race("view");
  pitwall::view::SseHub hub;
  std::optional<pitwall::view::LiveView> live;
  std::string replay;
  if (*rep) {
    const auto frames = pitwall::view::load_replay_frames(replay_path, accept_damaged);
    spdlog::info("{}: {} states, {} plans", replay_path, frames.states.size(), frames.plans.size());
    replay = pitwall::view::replay_json(frames);
  } else {
    auto config = pitwall::load_race_config(config_path);
    if (domain >= 0) config.mutable_transport()->set_domain(static_cast<uint32_t>(domain));
    if (drive_humans) drive = human_karts(config);
    live.emplace(config, drive, hub);
  }
  pitwall::view::ViewHttp server(http, hub, replay, [&](uint32_t kart, const auto& input, std::string& error) {
    if (live) return live->set_input(kart, input, error);
    error = "a replay is not driven";
    return false;
  });
  std::printf("pitwall-view: %s %s\n", live ? "live view at" : "replay at", server.url().c_str());
  std::fflush(stdout);
  serve_until_stopped(live, linger_s);
  if (live) spdlog::info("{} controls sent, {} inputs rejected", live->controls_sent(), server.bad_inputs());
  return 0;
} catch (const std::exception& e) {
  spdlog::error("{}", e.what());
  return pitwall::failure_exit(e);
}
