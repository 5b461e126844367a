// plan-time: the racing game's time model against the server's physics.
// Solo races of a planned controller in RaceSim (the server's own physics and
// referee), the planner called in-process on the lockstep schedule (a plan
// made from the state of tick T is in force from T + P, as
// agents/control_loop.h does), the controller's real low level driving the
// plan in force. For every plan, the predicted race time of its waypoint
// `horizon` checkpoints after the kart's last one (8: the plan horizon) is
// compared with the time the referee records when the kart gets there:
// error = achieved - predicted. Printed per track and controller: plans,
// median |error|, mean error, 90th percentile of |error|, the race time and
// the illegal lane changes. docs/mcts.md ("Time model") keeps the table.
// `--param CONTROLLER:key=value` sets a controller's parameter for a probe.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agents/controller.h"
#include "agents/parts/plan_reader.h"
#include "common/config.h"
#include "server/race_sim.h"
#include "tools/bench/bench.h"
#include "tools/lib/launch.h"

namespace pitwall::bench {
namespace {

constexpr uint32_t kAhead = 8;

// The controller's parameters are `params` (pitwall-bench --param) over the
// bench's own.
proto::RaceConfig solo(const std::string& track_path, const std::string& controller, int laps,
                       const cli::ControllerParams& params) {
  const double wear0 = proto::RaceConfig().physics().initial_wear();  // the physics' default
  SoloRace race{.controller = controller,
                .params = {},
                .track = track_path,
                .laps = laps,
                .time_limit_s = 300,
                .seed = 1,
                .domain = 0,
                .wear_min = wear0,
                .wear_max = wear0};
  if (const auto it = params.find(controller); it != params.end()) race.params = it->second;
  double wear = 0.0;
  proto::RaceConfig c = solo_config(race, wear);
  c.mutable_timing()->set_planner_hz(2.0);
  // The plan model is measured on plans the kart drives: alone, mcts-lqng's
  // plan gate would hand it none (agents/controllers/plan_gate.h).
  if (controller == "mcts-lqng") c.mutable_karts(0)->mutable_params()->insert({"plan_gap", "0"});
  return c;
}

struct Run {
  std::vector<double> errors;  // achieved - predicted, s
  double race_time = 0.0;
  int passages = 0, on_line = 0;  // passages with a waypoint in force, of which on the racing line
  int illegal = 0;
  bool finished = false;
};

// The kart's passages after `passed` up to its current one: each scores the
// predictions waiting for it (by passage counter) and counts whether the plan
// in force had a waypoint there, on the racing line or not.
void score_passages(const Track& track, const proto::KartState& me, uint32_t passed,
                    const std::optional<proto::Plan>& in_force, std::multimap<uint32_t, double>& predicted, Run& run) {
  for (uint32_t p = passed + 1; p <= me.passed(); ++p) {
    const int cp = static_cast<int>(p % static_cast<uint32_t>(track.num_checkpoints()));
    const double t = me.checkpoint_times(cp);
    auto [lo, hi] = predicted.equal_range(p);
    for (auto it = lo; it != hi; ++it) run.errors.push_back(t - it->second);
    predicted.erase(lo, hi);
    if (const proto::Waypoint* w = in_force ? plan::waypoint_at(in_force->waypoints(), p) : nullptr) {
      ++run.passages;
      run.on_line += w->racing_line() ? 1 : 0;
    }
  }
}

Run drive(const Track& track, const proto::RaceConfig& config) {
  sim::RaceSim sim(track, config);
  Controller ctl = make_controller(track, config, 0);
  const int per_state = ticks_per_state(config);
  const auto period = static_cast<uint64_t>(std::lround(config.timing().physics_hz() / config.timing().planner_hz()));
  std::optional<proto::Plan> pending, in_force;
  std::multimap<uint32_t, double> predicted;  // passage -> predicted race time
  Run run;
  proto::WorldState state;
  uint32_t passed = 0;
  while (!sim.over()) {
    sim.fill_state(state);
    const auto& me = state.karts(0);
    score_passages(track, me, passed, in_force, predicted, run);
    passed = me.passed();
    if (ctl.planner && state.tick() % period == 0) {
      in_force = pending;
      pending = ctl.planner->plan(state);
      pending->set_tick(state.tick());
      if (const proto::Waypoint* w = plan::waypoint_at(pending->waypoints(), me.passed() + kAhead))
        predicted.emplace(w->passed(), w->time());
    }
    const Controls cmd = ctl.tracker->control(state, in_force ? &*in_force : nullptr);
    sim.set_control(0, Controls{cmd.throttle, cmd.steer});
    for (int t = 0; t < per_state && !sim.over(); ++t) sim.step();
  }
  const proto::Results res = sim.results();
  if (res.karts_size() > 0) {
    run.finished = res.karts(0).finished();
    run.race_time = res.karts(0).finish_time();
    run.illegal = static_cast<int>(res.karts(0).illegal_lane_changes());
  }
  return run;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::lround(q * static_cast<double>(v.size() - 1))));
  return v[i];
}

// One row of the table: the run's arrival errors (median and p90 of their
// size, the mean with sign), race time, illegal changes, share on the line.
void print_row(const char* track, const std::string& controller, const Run& r) {
  std::vector<double> abs_err;
  double sum = 0.0;
  for (double e : r.errors) {
    abs_err.push_back(std::abs(e));
    sum += e;
  }
  const double mean = r.errors.empty() ? 0.0 : sum / static_cast<double>(r.errors.size());
  std::printf("  %-14s %-10s %6zu %12.3f %10.3f %11.3f %9.2f %8d %7.0f%%\n", track, controller.c_str(), r.errors.size(),
              quantile(abs_err, 0.5), mean, quantile(abs_err, 0.9), r.finished ? r.race_time : -1.0, r.illegal,
              r.passages > 0 ? 100.0 * r.on_line / r.passages : 0.0);
  std::fflush(stdout);
}

int bench_plan_time(const Args& a) {
  struct Case {
    const char* track;
    int laps;
  };
  const std::vector<Case> cases = {{"oval", 4}, {"complex", 3}, {"long-straight", 3}};
  const std::vector<std::string> controllers = {"mcts-lqng", "fixed-lqng", "mcts-rl", "fixed-rl"};
  std::printf("  %-14s %-10s %6s %12s %10s %11s %9s %8s %8s\n", "track", "controller", "plans", "median|err|",
              "mean err", "p90 |err|", "race s", "illegal", "on line");
  for (const Case& c : cases) {
    const std::string path = a.source_dir + "/tracks/" + c.track + ".track";
    const Track track = Track::load(path);
    for (const std::string& ctl : controllers)
      print_row(c.track, ctl, drive(track, solo(path, ctl, a.quick ? 1 : c.laps, a.params)));
  }
  std::printf(
      "  (error = achieved - predicted arrival %u checkpoints ahead of the kart's last one at planning;\n"
      "   solo, lockstep schedule at planner_hz 2, RaceSim physics; race s -1: did not finish;\n"
      "   on line: passages whose waypoint in force chose the racing line)\n",
      kAhead);
  return 0;
}

const Register reg("plan-time", "racing game's predicted vs achieved arrival 8 checkpoints ahead (RaceSim)",
                   bench_plan_time);

}  // namespace
}  // namespace pitwall::bench
