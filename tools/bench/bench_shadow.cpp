// The tournament's shadow planner (tools/tournament/shadow.h): the cost of
// the plan metrics of one race's unplanned karts per search budget, on the
// replay of configs/race-2v2-lqng.race (complex track, 3 laps, two fixed-lqng
// karts measured against the shadow planner), raced once in the work folder.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "common/config.h"
#include "tools/bench/bench.h"
#include "tools/lib/launch.h"
#include "tools/tournament/metrics.h"

namespace pitwall::bench {
namespace {

using clock = std::chrono::steady_clock;

int bench_shadow(const Args& a) {
  auto opt = race_options(a, a.source_dir + "/configs/race-2v2-lqng.race", a.work_dir + "/shadow", 153);
  opt.render = false;
  const auto r = launch_race(opt);
  if (!r.ok) {
    spdlog::error("race failed: {}", r.error);
    return 1;
  }
  const std::string replay = opt.out_dir + "/race.replay";
  std::printf(
      "  %.1f s race; budget: s per race for its 2 unplanned karts, ms per plan, their mean lane dist / vel diff\n",
      r.results.race_time());
  const std::vector<int64_t> budgets =
      a.quick ? std::vector<int64_t>{250} : std::vector<int64_t>{250, 500, 1000, 2500, 5000};
  for (const int64_t it : budgets) {
    const auto t0 = clock::now();
    const auto tracking = tournament::plan_tracking_file(replay, false, tournament::kLaneDeadZone, it);
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    const auto base0 = clock::now();
    (void)tournament::plan_tracking_file(replay);
    const double base = std::chrono::duration<double>(clock::now() - base0).count();
    uint32_t samples = 0;
    double lane = 0, vel = 0, plans = 0;
    for (const auto& [kart, t] : tracking)
      if (t.shadow) {
        samples += t.samples;
        lane += t.lane_distance_sum;
        vel += t.velocity_difference_sum;
        plans += 1;
      }
    const double per_kart_plans = r.results.race_time() * load_race_config(opt.config_path).timing().planner_hz();
    std::printf(
        "  %5ld iterations: %6.2f s per race (%.2f s without the shadow), %5.1f ms per plan, lane dist %.3f m, "
        "vel diff %.3f m/s over %u passages\n",
        static_cast<long>(it), s, base, 1000.0 * (s - base) / std::max(1.0, plans * per_kart_plans),
        samples ? lane / samples : 0.0, samples ? vel / samples : 0.0, samples);
  }
  return 0;
}

const Register reg("shadow", "tournament shadow planner: cost per race and per plan by search budget", bench_shadow);

}  // namespace
}  // namespace pitwall::bench
