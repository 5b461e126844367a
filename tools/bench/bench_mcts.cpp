// Benchmark `mcts`: the high-level tactical planner (agents/racing_game +
// agents/mcts) on one core.
//  1. Simulations (MCTS iterations, each a full playout to the horizon) per
//     second for 4 players, horizon 8, 36 actions, on three race situations;
//     plan latency (make_game + search + line + proto::Plan) at the lockstep
//     default of 20000 iterations. Target (issue 3): >= 200,000 simulations/s.
//  2. Plan quality against budget: at the iteration counts that the measured
//     rate gives in 20 ms and in 0.9 s (the paper's replanning budget), over
//     several seeds: agreement of the ego's first three waypoints (lane and
//     speed band) with a reference plan searched with 100x the budget (10x
//     with --quick), and the expected score of the chosen first move: the
//     reference search's estimate of the ego's objective (seconds, lower is
//     better) after that move.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "agents/racing_game/from_state.h"
#include "agents/racing_game/planner.h"
#include "tools/bench/bench.h"

namespace pitwall::bench {
namespace {

using clock = std::chrono::steady_clock;
using namespace pitwall::racing;

struct KartSpec {
  int checkpoint;
  int lane;
  double speed;
  double time;  // passage time of its checkpoint
  int team;
};

proto::WorldState world(const Track& track, const std::vector<KartSpec>& karts) {
  proto::WorldState w;
  w.set_tick(5000);
  w.set_time(50.0);
  const int tau = track.num_checkpoints();
  for (size_t i = 0; i < karts.size(); ++i) {
    const auto& k = karts[i];
    auto* s = w.add_karts();
    s->set_kart(static_cast<uint32_t>(i + 1));
    s->set_team(static_cast<uint32_t>(k.team));
    s->set_checkpoint(static_cast<uint32_t>(k.checkpoint));
    s->set_passed(static_cast<uint32_t>(tau + k.checkpoint));
    s->set_lap(1);
    s->set_s(track.checkpoint(k.checkpoint).s + 1.0);
    s->set_offset(track.lane_offset(k.lane));
    s->set_lane(static_cast<uint32_t>(k.lane));
    s->set_on_straight(track.is_straight(k.checkpoint));
    s->set_speed(k.speed);
    s->set_wear(0.3);
    for (int c = 0; c < tau; ++c) s->add_checkpoint_times(c == k.checkpoint ? k.time : -1.0);
  }
  return w;
}

struct Scenario {
  const char* name;
  std::vector<KartSpec> karts;  // kart 0 is the ego; it moves first
};

std::vector<Scenario> scenarios() {
  return {
      // The pack on the straight before the first corner, two teams interleaved.
      {"straight pack",
       {{2, 1, 12.2, 40.00, 1}, {2, 2, 12.6, 40.12, 2}, {2, 0, 13.1, 40.31, 1}, {3, 3, 11.0, 39.60, 2}}},
      // Into the S-bends (curves of radius 8.5-15.5 m, 80 degrees).
      {"S-bend", {{3, 2, 11.4, 30.00, 1}, {3, 1, 12.8, 30.15, 2}, {4, 3, 10.8, 29.35, 2}, {3, 0, 13.6, 30.40, 1}}},
      // Before the tight 90-degree corner (lane radii 2.5-9.5 m).
      {"tight corner",
       {{8, 3, 13.2, 70.00, 1}, {8, 2, 13.9, 70.08, 2}, {9, 0, 12.0, 69.10, 1}, {8, 1, 12.4, 70.35, 2}}},
  };
}

struct Line {
  std::vector<std::pair<int, int>> ego;  // (lane, speed cm/s) of the ego's waypoints
  int32_t first_action = -1;
};

Line ego_line(const TacticalPlan& p) {
  Line l;
  for (const auto& m : p.line)
    if (m.player == 0) {
      if (l.first_action < 0) l.first_action = m.action;
      l.ego.emplace_back(m.after.lane, m.after.speed_cms);
    }
  return l;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// 1. Throughput and latency; returns the mean wall-clock simulation rate.
double throughput(const Track& track, const proto::RaceConfig& config, const std::vector<Scenario>& cases, bool quick) {
  const int64_t sim_iters = quick ? 40000 : 400000;
  // Wall-clock rates depend on what else runs on the machine; the CPU-time
  // rate (process CPU seconds, single-threaded) is the one-core figure.
  std::printf("\n%-14s %8s %12s %14s %10s %12s\n", "situation", "players", "sims/s wall", "sims/CPU-s", "nodes",
              "plan 20k ms");
  double total_rate = 0.0, total_cpu_rate = 0.0;
  for (const auto& sc : cases) {
    const auto state = world(track, sc.karts);
    const RacingGame g = make_game(state, track, config, 0);
    SearchParams sp;
    sp.iterations = sim_iters;
    TacticalPlanner planner(sp);
    const auto t0 = clock::now();
    const std::clock_t c0 = std::clock();
    const TacticalPlan p = planner.plan(g, 1);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double sec = std::chrono::duration<double>(clock::now() - t0).count();
    const double rate = static_cast<double>(p.search.iterations) / sec;
    const double cpu_rate = static_cast<double>(p.search.iterations) / cpu;
    total_rate += rate;
    total_cpu_rate += cpu_rate;
    SearchParams lp;  // the lockstep default
    TacticalPlanner latency_planner(lp);
    std::vector<double> ms;
    for (int r = 0; r < (quick ? 3 : 9); ++r) {
      const auto a = clock::now();
      const RacingGame game = make_game(state, track, config, 0);
      const TacticalPlan tp = latency_planner.plan(game, static_cast<uint64_t>(r) + 1);
      const proto::Plan plan = to_proto(tp, game, track, state, "mcts-pursuit");
      ms.push_back(std::chrono::duration<double, std::milli>(clock::now() - a).count());
      if (plan.waypoints_size() == 0) std::printf("  (empty plan!)\n");
    }
    std::printf("%-14s %8d %12.0f %14.0f %10zu %12.2f\n", sc.name, g.num_players(), rate, cpu_rate, p.search.nodes,
                median(ms));
    std::fflush(stdout);
  }
  const double rate = total_rate / static_cast<double>(cases.size());
  std::printf("mean %.0f simulations/s wall, %.0f per CPU second (target >= 200000 on one core)\n", rate,
              total_cpu_rate / static_cast<double>(cases.size()));
  return rate;
}

// One situation of the quality table: `seeds` searches of `iters` iterations
// against a reference search of `factor` times as many.
void quality_of(const Track& track, const proto::RaceConfig& config, const Scenario& sc, int64_t iters, int factor,
                int seeds, double budget_s) {
  const auto state = world(track, sc.karts);
  const RacingGame g = make_game(state, track, config, 0);
  SearchParams rp;
  rp.iterations = iters * factor;
  rp.max_nodes = size_t{4} << 20;
  TacticalPlanner ref_planner(rp);
  const TacticalPlan ref = ref_planner.plan(g, 999);
  const Line ref_line = ego_line(ref);
  // The reference's value of each first move (root player = the ego).
  auto ref_score = [&](int32_t a) {
    for (const auto& c : ref.search.root_children)
      if (c.action == a) return c.mean;
    return -1e9;
  };
  // Returns are -score / ((1 + zeta(|mu| - 1)) time_scale): back to seconds.
  int team_size = 0;
  for (int i = 0; i < g.num_players(); ++i) team_size += g.model().team[i] == g.model().team[0];
  const double to_seconds = -(1.0 + g.model().params.zeta * (team_size - 1)) * g.model().params.time_scale_s;
  double first = 0, three = 0, score = 0;
  SearchParams sp;
  sp.iterations = iters;
  TacticalPlanner planner(sp);
  for (int s = 0; s < seeds; ++s) {
    const TacticalPlan p = planner.plan(g, static_cast<uint64_t>(s) + 1);
    const Line l = ego_line(p);
    first += (!l.ego.empty() && !ref_line.ego.empty() && l.ego[0] == ref_line.ego[0]) ? 1 : 0;
    int agree = 0;
    for (size_t k = 0; k < 3 && k < l.ego.size() && k < ref_line.ego.size(); ++k) agree += l.ego[k] == ref_line.ego[k];
    three += agree / 3.0;
    score += ref_score(l.first_action) * to_seconds;
  }
  std::printf("%-14s %6.0fms %10lld %9.0f%% %11.0f%% %14.3f %14.3f\n", sc.name, budget_s * 1000,
              static_cast<long long>(iters), 100.0 * first / seeds, 100.0 * three / seeds, score / seeds,
              ref_score(ref_line.first_action) * to_seconds);
  std::fflush(stdout);
}

int run(const Args& args) {
  const Track track = Track::load(args.source_dir + "/tracks/complex.track");
  proto::RaceConfig config;
  config.set_track(track.name());
  config.set_laps(3);
  const auto cases = scenarios();
  std::printf("mcts: %u hardware threads; one search thread; complex track, 4 players, horizon 8, %d actions\n",
              std::thread::hardware_concurrency(),
              make_game(world(track, cases[0].karts), track, config, 0).model().actions);
  const double rate = throughput(track, config, cases, args.quick);
  std::printf("(budgets below use the wall rate: what a planner thread gets on this machine now)\n");

  // 2. Quality against budget.
  const int factor = args.quick ? 10 : 100;
  const int seeds = args.quick ? 3 : 5;
  std::printf("\nquality: reference = %dx the budget; %d seeds per situation\n", factor, seeds);
  std::printf("%-14s %8s %10s %10s %12s %14s %14s\n", "situation", "budget", "iters", "first wp", "first 3 wps",
              "E[score] s", "ref best s");
  for (const double budget_s : {0.02, 0.9}) {
    const int64_t iters = std::max<int64_t>(100, static_cast<int64_t>(rate * budget_s));
    for (const auto& sc : cases) quality_of(track, config, sc, iters, factor, seeds, budget_s);
  }
  return 0;
}

const Register reg("mcts", "tactical planner: simulations/s, plan latency, plan quality against budget", run);

}  // namespace
}  // namespace pitwall::bench
