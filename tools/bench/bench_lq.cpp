// Benchmark `lq`: solve time of the N-player feedback Nash LQ solver
// (agents/lq/nash.h) for 2, 4 and 8 players at horizons 3, 10 and 50 steps,
// 4 states and 2 inputs per player (the racing game's sizes: joint state
// 4N, joint input 2N), random convex time-varying data with cross-control
// costs, on two kinds of game: dense B (every input drives every state) and
// block-sparse B (each player's inputs drive only 2 of its own 4 states, the
// racing game's shape). Each is timed in full mode, gains-only mode, and
// gains-only on the general dense path (SolverOptions::structured = false)
// in the same run, for the speed-up of the structured path; plus the
// complete low-level racing game (agents/lq_game: building the matrices and
// solving) for 1, 2 and 4 karts at its default horizon.
// Targets (issue 13): 4 players x 3 steps under 20 us; 4 x 50 under 1 ms.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "agents/lq/nash.h"
#include "agents/lq_game/racing_lq.h"
#include "tools/bench/bench.h"

namespace pitwall::bench {
namespace {

using clock = std::chrono::steady_clock;

// Near-identity A, small B (block-sparse: input j of player j / 2 drives only
// state 4 (j / 2) + 2 + j % 2, as in the racing game).
void random_dynamics(lq::Game& g, int horizon, bool block_sparse, std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = g.states(), M = g.total_inputs();
  for (int t = 0; t < horizon; ++t) {
    g.A(t).setIdentity();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) g.A(t)(i, j) += 0.05 * u(gen);
    // Block-sparse: input j (player j / 2) drives only state 4 (j / 2) + 2 + j % 2.
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < M; ++j) {
        const double b = 0.1 * u(gen);
        if (!block_sparse || i == 4 * (j / 2) + 2 + j % 2) g.B(t)(i, j) = b;
      }
  }
}

// Random positive semi-definite Q, linear terms, R = I (own) or 0.1 I (others').
void random_costs(lq::Game& g, int players, int horizon, std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = g.states();
  for (int i = 0; i < players; ++i) {
    for (int t = 0; t <= horizon; ++t) {
      Eigen::MatrixXd G(n, n);
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) G(a, b) = u(gen);
      g.Q(i, t) = G * G.transpose() / n;
      for (int a = 0; a < n; ++a) g.l(i, t)(a) = u(gen);
    }
    for (int t = 0; t < horizon; ++t)
      for (int j = 0; j < players; ++j) {
        g.R(i, j, t) = (j == i ? 1.0 : 0.1) * Eigen::Matrix2d::Identity();
        g.r(i, j, t) << u(gen), u(gen);
      }
  }
}

lq::Game make_game(int players, int horizon, uint64_t seed, bool block_sparse) {
  lq::Game g(lq::Dimensions{4 * players, std::vector<int>(static_cast<size_t>(players), 2), horizon});
  std::mt19937_64 gen(seed);
  random_dynamics(g, horizon, block_sparse, gen);
  random_costs(g, players, horizon, gen);
  return g;
}

// Per-solve times over `batches` batches: thread CPU time (min and median;
// it does not count time the thread was descheduled, so it is the figure to
// quote on a machine shared with other work) and the wall-clock median.
struct Timing {
  double min_us, median_us, wall_median_us;  // thread CPU time (min, median); wall clock (median)
};

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

template <typename F>
Timing time_it(F&& f, int batches, int per_batch) {
  std::vector<double> us, wall;
  for (int b = 0; b < batches; ++b) {
    const auto t0 = clock::now();
    const double c0 = thread_cpu_us();
    for (int k = 0; k < per_batch; ++k) f();
    us.push_back((thread_cpu_us() - c0) / per_batch);
    wall.push_back(std::chrono::duration<double, std::micro>(clock::now() - t0).count() / per_batch);
  }
  std::sort(us.begin(), us.end());
  std::sort(wall.begin(), wall.end());
  return {us.front(), us[us.size() / 2], wall[wall.size() / 2]};
}

// Median thread CPU time of one solve of g (about 0.2 s of solves; 0.04 s quick).
Timing time_solver(const lq::Game& g, lq::SolverOptions so, bool quick, double& sink) {
  lq::Solver solver(g.dims(), so);
  solver.solve(g);
  const auto t0 = clock::now();
  solver.solve(g);
  const double one = std::max(1e-7, std::chrono::duration<double>(clock::now() - t0).count());
  const int per_batch = std::max(1, static_cast<int>((quick ? 0.001 : 0.005) / one));
  return time_it([&] { sink += solver.solve(g).regularised + solver.alpha(0)(0); }, 40, per_batch);
}

void bench_solver(const Args& a, double& sink) {
  std::printf("  feedback Nash LQ solve (coupled Riccati), 4 states + 2 inputs per player, microseconds per solve\n");
  std::printf("  full: gains and values at every stage; gains-only: values_at_start = false (what lq_game uses);\n");
  std::printf(
      "  general: gains-only on the general dense path (structured = false); speed-up = general / gains-only\n");
  std::printf("  %-7s %-7s %-6s %9s %9s %12s %9s %9s %12s %8s\n", "players", "horizon", "B", "full med", "wall med",
              "gains-only min", "cpu med", "wall med", "general med", "speed-up");
  for (int sparse = 0; sparse < 2; ++sparse)
    for (int players : {2, 4, 8})
      for (int horizon : {3, 10, 50}) {
        const lq::Game g = make_game(players, horizon, 42, sparse == 1);
        lq::SolverOptions full, lean, general;
        lean.values_at_start = false;
        general.values_at_start = false;
        general.structured = false;
        const Timing tf = time_solver(g, full, a.quick, sink);
        const Timing tl = time_solver(g, lean, a.quick, sink);
        const Timing tg = time_solver(g, general, a.quick, sink);
        std::printf("  %-7d %-7d %-6s %9.2f %9.2f %12.2f %9.2f %9.2f %12.2f %7.2fx\n", players, horizon,
                    sparse ? "sparse" : "dense", tf.median_us, tf.wall_median_us, tl.min_us, tl.median_us,
                    tl.wall_median_us, tg.median_us, tg.median_us / tl.median_us);
      }
}

int bench_lq(const Args& a) {
  double sink = 0.0;
  bench_solver(a, sink);
  std::printf("  low-level racing game (lq_game: references, matrices and solve), default horizon 3 x 0.02 s\n");
  std::printf("  %-8s %11s %11s %11s\n", "karts", "cpu min us", "cpu med", "wall med");
  for (int karts : {1, 2, 4}) {
    lq_game::RacingGame game{lq_game::Options{}};
    std::vector<lq_game::Kart> ks;
    for (int i = 0; i < karts; ++i) {
      lq_game::Kart k;
      k.x = 1.5 * i;
      k.y = (i % 2) * 1.5;
      k.v = 10.0 + i;
      k.heading = 0.05 * i;
      k.team = i % 2 + 1;
      k.target_x = k.x + 6.0;
      k.target_y = k.y + 0.5;
      k.target_speed = 12.0;
      ks.push_back(k);
    }
    const int per_batch = a.quick ? 200 : 2000;
    const Timing t = time_it([&] { sink += game.solve(ks, 0).accel; }, 40, per_batch);
    std::printf("  %-8d %11.2f %11.2f %11.2f\n", karts, t.min_us, t.median_us, t.wall_median_us);
  }
  if (!std::isfinite(sink)) std::printf("  (non-finite result)\n");
  return 0;
}

const Register reg("lq", "N-player feedback Nash LQ solve time; low-level racing game solve time", bench_lq);

}  // namespace
}  // namespace pitwall::bench
