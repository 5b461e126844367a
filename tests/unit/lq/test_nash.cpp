// Feedback Nash LQ solver (agents/lq/nash.h) against independent
// calculations: a standalone LQR Riccati recursion, best responses computed
// player by player, a two-player scalar game solved by hand, the convexity
// check on a concave cost, and no heap allocation per solve.
#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>

#include "agents/lq/nash.h"

// Allocation counting for this test executable. Eigen allocates with
// std::malloc (not operator new), so both are hooked: operator new is
// overridden, and malloc/calloc/realloc are interposed (glibc's
// __libc_malloc family does the work). Sanitizer builds (ASan, TSan) own
// malloc themselves and run before any hook could, so there the hooks are
// left out and the allocation test is skipped.
#if defined(__SANITIZE_ADDRESS__) || defined(PITWALL_TSAN)  // cmake/tsan-protobuf.h
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
namespace {
std::atomic<long> g_allocations{0};
}
#if !defined(__SANITIZE_ADDRESS__) && !defined(PITWALL_TSAN)
extern "C" {
// NOLINTBEGIN(bugprone-reserved-identifier): glibc's own allocator entry points, declared to forward to.
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
// NOLINTEND(bugprone-reserved-identifier)
void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  if (void* p = __libc_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
#endif

using namespace pitwall::lq;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

struct Rng {
  std::mt19937_64 gen;
  explicit Rng(uint64_t seed) : gen(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen); }
  MatrixXd matrix(int r, int c, double scale = 1.0) {
    MatrixXd m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = uniform(-scale, scale);
    return m;
  }
  VectorXd vector(int n, double scale = 1.0) {
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = uniform(-scale, scale);
    return v;
  }
  // Symmetric positive semidefinite (G G') plus `shift` I.
  MatrixXd psd(int n, double shift) {
    const MatrixXd g = matrix(n, n);
    return g * g.transpose() + shift * MatrixXd::Identity(n, n);
  }
};

// A random time-varying game: stable-ish dynamics, convex costs, linear
// terms, affine dynamics, cross-control costs R_ij (j != i) on every player.
Game random_game(const Dimensions& d, uint64_t seed) {
  Rng rng(seed);
  Game g(d);
  const int n = d.states, T = d.horizon, N = d.players();
  for (int t = 0; t < T; ++t) {
    g.A(t) = MatrixXd::Identity(n, n) + rng.matrix(n, n, 0.3);
    g.B(t) = rng.matrix(n, g.total_inputs(), 0.8);
    g.c(t) = rng.vector(n, 0.5);
  }
  for (int i = 0; i < N; ++i) {
    for (int t = 0; t <= T; ++t) {
      g.Q(i, t) = rng.psd(n, 0.1);
      g.l(i, t) = rng.vector(n);
    }
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < N; ++j) {
        // Own input cost positive definite; cost on the others' inputs PSD.
        g.R(i, j, t) = rng.psd(d.inputs[static_cast<size_t>(j)], j == i ? 1.0 : 0.0);
        g.r(i, j, t) = rng.vector(d.inputs[static_cast<size_t>(j)]);
      }
  }
  return g;
}

// Standalone single-player LQR with affine dynamics and linear costs:
//   x+ = A x + B u + c, cost sum_t 0.5x'Qx + l'x + 0.5u'Ru + r'u (+ terminal),
// u = -K x - k with K = (R + B'VB)^-1 B'VA, k = (R + B'VB)^-1 (B'(Vc + v) + r),
// V = Q + A'VA - A'VB K, v = l + (A - BK)'(V(c - Bk) + v) + K'(Rk - r).
struct Lqr {
  std::vector<MatrixXd> K, V;
  std::vector<VectorXd> k, v;
};
Lqr standalone_lqr(const std::vector<MatrixXd>& A, const std::vector<MatrixXd>& B, const std::vector<VectorXd>& c,
                   const std::vector<MatrixXd>& Q, const std::vector<VectorXd>& l, const std::vector<MatrixXd>& R,
                   const std::vector<VectorXd>& r) {
  const size_t T = A.size();
  Lqr out;
  out.K.resize(T);
  out.k.resize(T);
  out.V.resize(T + 1);
  out.v.resize(T + 1);
  out.V[T] = Q[T];
  out.v[T] = l[T];
  for (size_t s = T; s-- > 0;) {
    const MatrixXd& V = out.V[s + 1];
    const VectorXd& v = out.v[s + 1];
    const MatrixXd H = R[s] + B[s].transpose() * V * B[s];
    const MatrixXd K = H.ldlt().solve(B[s].transpose() * V * A[s]);
    const VectorXd k = H.ldlt().solve(B[s].transpose() * (V * c[s] + v) + r[s]);
    const MatrixXd F = A[s] - B[s] * K;
    const VectorXd beta = c[s] - B[s] * k;
    out.K[s] = K;
    out.k[s] = k;
    out.V[s] = Q[s] + A[s].transpose() * V * A[s] - A[s].transpose() * V * B[s] * K;
    out.V[s] = (0.5 * (out.V[s] + out.V[s].transpose())).eval();
    out.v[s] = l[s] + F.transpose() * (V * beta + v) + K.transpose() * (R[s] * k - r[s]);
  }
  return out;
}

}  // namespace

TEST_CASE("one player: the solver equals a standalone LQR Riccati recursion") {
  const Dimensions d{5, {3}, 12};
  const Game g = random_game(d, 11);
  Solver solver(d);
  const SolveResult res = solver.solve(g);
  REQUIRE(res.ok);
  CHECK(res.regularised == 0);
  std::vector<MatrixXd> A, B, Q, R;
  std::vector<VectorXd> c, l, r;
  for (int t = 0; t < d.horizon; ++t) {
    A.push_back(g.A(t));
    B.push_back(g.B(t));
    c.push_back(g.c(t));
    R.push_back(g.R(0, t));
    r.push_back(g.r(0, t));
  }
  for (int t = 0; t <= d.horizon; ++t) {
    Q.push_back(g.Q(0, t));
    l.push_back(g.l(0, t));
  }
  const Lqr lqr = standalone_lqr(A, B, c, Q, l, R, r);
  for (int t = 0; t < d.horizon; ++t) {
    CAPTURE(t);
    CHECK((solver.P(t) - lqr.K[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() <
          1e-9 * (1 + lqr.K[static_cast<size_t>(t)].norm()));
    CHECK((solver.alpha(t) - lqr.k[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() <
          1e-9 * (1 + lqr.k[static_cast<size_t>(t)].norm()));
    CHECK((solver.Z(0, t) - lqr.V[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() <
          1e-9 * (1 + lqr.V[static_cast<size_t>(t)].norm()));
    CHECK((solver.zeta(0, t) - lqr.v[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() <
          1e-9 * (1 + lqr.v[static_cast<size_t>(t)].norm()));
  }

  // The value from x0 equals the cost of rolling the feedback law out.
  const VectorXd x0 = Rng(5).vector(d.states);
  VectorXd x = x0;
  double cost = 0.0;
  for (int t = 0; t < d.horizon; ++t) {
    const VectorXd u = -solver.P(t) * x - solver.alpha(t);
    cost += 0.5 * x.dot(g.Q(0, t) * x) + g.l(0, t).dot(x) + 0.5 * u.dot(g.R(0, t) * u) + g.r(0, t).dot(u);
    x = g.A(t) * x + g.B(t) * u + g.c(t);
  }
  cost += 0.5 * x.dot(g.Q(0, d.horizon) * x) + g.l(0, d.horizon).dot(x);
  CHECK(solver.value(0, 0, x0) == doctest::Approx(cost).epsilon(1e-9));
}

TEST_CASE("N players: each player's feedback gains are a best response to the others'") {
  for (const Dimensions& d : {Dimensions{6, {2, 1, 3}, 8}, Dimensions{8, {2, 2, 2, 2}, 5}}) {
    const Game g = random_game(d, 100 + static_cast<uint64_t>(d.players()));
    Solver solver(d);
    const SolveResult res = solver.solve(g);
    REQUIRE(res.ok);
    REQUIRE(res.regularised == 0);
    const int T = d.horizon, N = d.players();
    for (int i = 0; i < N; ++i) {
      CAPTURE(i);
      // Player i's single-player problem with u_j = -P_j x - alpha_j (j != i)
      // substituted: A_i = A - sum B_j P_j, c_i = c - sum B_j alpha_j,
      // Q_i += sum P_j' R_ij P_j, l_i += sum P_j'(R_ij alpha_j - r_ij).
      std::vector<MatrixXd> A, B, Q, R;
      std::vector<VectorXd> c, l, r;
      for (int t = 0; t < T; ++t) {
        MatrixXd At = g.A(t);
        VectorXd ct = g.c(t);
        MatrixXd Qt = g.Q(i, t);
        VectorXd lt = g.l(i, t);
        for (int j = 0; j < N; ++j) {
          if (j == i) continue;
          const MatrixXd Pj = solver.P(t, j);
          const VectorXd aj = solver.alpha(t, j);
          At -= g.B(t, j) * Pj;
          ct -= g.B(t, j) * aj;
          const MatrixXd Rij = g.R(i, j, t);
          const VectorXd rij = g.r(i, j, t);
          Qt += Pj.transpose() * Rij * Pj;
          lt += Pj.transpose() * (Rij * aj - rij);
        }
        A.push_back(At);
        B.push_back(g.B(t, i));
        c.push_back(ct);
        Q.push_back(Qt);
        l.push_back(lt);
        R.push_back(g.R(i, i, t));
        r.push_back(g.r(i, i, t));
      }
      Q.push_back(g.Q(i, T));
      l.push_back(g.l(i, T));
      const Lqr br = standalone_lqr(A, B, c, Q, l, R, r);
      for (int t = 0; t < T; ++t) {
        CAPTURE(t);
        const MatrixXd Pi = solver.P(t, i);
        const VectorXd ai = solver.alpha(t, i);
        CHECK((Pi - br.K[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() < 1e-9);
        CHECK((ai - br.k[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() < 1e-9);
        CHECK((solver.Z(i, t) - br.V[static_cast<size_t>(t)]).cwiseAbs().maxCoeff() <
              1e-9 * (1 + br.V[static_cast<size_t>(t)].norm()));
      }
    }
  }
}

TEST_CASE("two-player scalar game against a hand calculation") {
  // x+ = x + u1 + 2 u2 (a = 1, b1 = 1, b2 = 2), two stages.
  // Player 1: r1 = 1, Q1 = 1 at t = 1, terminal q1 = 2. Player 2: r2 = 2, Q2 = 1 at t = 1, terminal q2 = 1.
  // Stage 1 (last), Z = terminal q:
  //   P1: u1 + 2 (x + u1 + 2 u2) = 0   ->  3 u1 + 4 u2 = -2x
  //   P2: 2 u2 + 2 (x + u1 + 2 u2) = 0  ->  u1 + 3 u2 = -x
  //   => u2 = -x/5, u1 = -2x/5: P1 = 0.4, P2 = 0.2; closed loop F = 1 - 0.4 - 0.4 = 0.2.
  //   Z1(1) = Q1 + r1 P1^2 + F^2 q1 = 1 + 0.16 + 0.08 = 1.24
  //   Z2(1) = Q2 + r2 P2^2 + F^2 q2 = 1 + 0.08 + 0.04 = 1.12
  // Stage 0:
  //   P1: u1 + 1.24 (x + u1 + 2 u2) = 0     -> 2.24 u1 + 2.48 u2 = -1.24 x
  //   P2: 2 u2 + 2 * 1.12 (x + u1 + 2 u2) = 0 -> 2.24 u1 + 6.48 u2 = -2.24 x
  //   => 4 u2 = -x: P2 = 0.25; 2.24 u1 = -1.24x + 0.62x: P1 = 0.62 / 2.24 = 0.276785714...
  const Dimensions d{1, {1, 1}, 2};
  Game g(d);
  for (int t = 0; t < 2; ++t) {
    g.A(t)(0, 0) = 1.0;
    g.B(t, 0)(0, 0) = 1.0;
    g.B(t, 1)(0, 0) = 2.0;
    g.R(0, 0, t)(0, 0) = 1.0;
    g.R(1, 1, t)(0, 0) = 2.0;
  }
  g.Q(0, 1)(0, 0) = 1.0;
  g.Q(1, 1)(0, 0) = 1.0;
  g.Q(0, 2)(0, 0) = 2.0;
  g.Q(1, 2)(0, 0) = 1.0;
  Solver solver(d);
  REQUIRE(solver.solve(g).ok);
  CHECK(solver.P(1, 0)(0, 0) == doctest::Approx(0.4).epsilon(1e-12));
  CHECK(solver.P(1, 1)(0, 0) == doctest::Approx(0.2).epsilon(1e-12));
  CHECK(solver.Z(0, 1)(0, 0) == doctest::Approx(1.24).epsilon(1e-12));
  CHECK(solver.Z(1, 1)(0, 0) == doctest::Approx(1.12).epsilon(1e-12));
  CHECK(solver.P(0, 1)(0, 0) == doctest::Approx(0.25).epsilon(1e-12));
  CHECK(solver.P(0, 0)(0, 0) == doctest::Approx(0.62 / 2.24).epsilon(1e-12));
  CHECK(solver.alpha(0).norm() == 0.0);

  // Cross-control cost: player 1 also pays 0.5 * 3 u2^2 (R_12 = 3). It does
  // not change player 1's own condition (u2 is not its decision) but does
  // change its value: Z1(1) = 1.24 + 3 * 0.2^2 = 1.36.
  for (int t = 0; t < 2; ++t) g.R(0, 1, t)(0, 0) = 3.0;
  REQUIRE(solver.solve(g).ok);
  CHECK(solver.P(1, 0)(0, 0) == doctest::Approx(0.4).epsilon(1e-12));
  CHECK(solver.Z(0, 1)(0, 0) == doctest::Approx(1.36).epsilon(1e-12));
  // Stage 0 with Z1(1) = 1.36: 2.36 u1 + 2.72 u2 = -1.36x and 2.24 u1 + 6.48 u2 = -2.24x
  //   Cramer: det = 2.36 * 6.48 - 2.72 * 2.24 = 15.2928 - 6.0928 = 9.2,
  //   u2 = (2.36 * (-2.24x) - 2.24 * (-1.36x)) / 9.2 = -2.24x / 9.2
  const double p2 = 2.24 / 9.2;
  CHECK(solver.P(0, 1)(0, 0) == doctest::Approx(p2).epsilon(1e-12));
  CHECK(solver.P(0, 0)(0, 0) == doctest::Approx((1.36 - 2.72 * p2) / 2.36).epsilon(1e-12));
}

TEST_CASE("the convexity check fires on a concave cost, the regularised solve stays finite and is counted") {
  // x+ = x + u, one stage, r = 1, terminal q = -4: H = r + b^2 q = -3 (concave).
  // lambda0 = 1e-6 * max(1, |H|) = 3e-6; doubling: 3e-6 * 2^19 = 1.572864 (H + lambda < 0),
  // 3e-6 * 2^20 = 3.145728 (PD), then one more doubling: lambda = 6.291456.
  // Regularised H = -3 + 6.291456 = 3.291456; P = H^-1 b q a = -4 / 3.291456.
  const Dimensions d{1, {1}, 1};
  Game g(d);
  g.A(0)(0, 0) = 1.0;
  g.B(0)(0, 0) = 1.0;
  g.R(0, 0)(0, 0) = 1.0;
  g.Q(0, 1)(0, 0) = -4.0;
  Solver solver(d);
  const SolveResult res = solver.solve(g);
  CHECK(res.ok);
  CHECK(res.regularised == 1);
  CHECK(solver.last_regularisations() == 1);
  CHECK(solver.total_regularisations() == 1);
  CHECK(solver.lambda(0, 0) == doctest::Approx(6.291456).epsilon(1e-12));
  CHECK(solver.P(0)(0, 0) == doctest::Approx(-4.0 / 3.291456).epsilon(1e-12));
  CHECK(std::isfinite(solver.Z(0, 0)(0, 0)));
  // Value of the regularised game: F = 1 + 4/3.291456, Z = (r + lambda) P^2 + q F^2.
  const double P = -4.0 / 3.291456, F = 1.0 - P;
  CHECK(solver.Z(0, 0)(0, 0) == doctest::Approx((1.0 + 6.291456) * P * P - 4.0 * F * F).epsilon(1e-12));
  // The counter accumulates over solves; a convex problem adds nothing.
  solver.solve(g);
  CHECK(solver.total_regularisations() == 2);
  g.Q(0, 1)(0, 0) = 4.0;
  const SolveResult convex = solver.solve(g);
  CHECK(convex.regularised == 0);
  CHECK(solver.lambda(0, 0) == 0.0);
  CHECK(solver.total_regularisations() == 2);

  // A concave multi-player game (two players pushing each other apart harder
  // than their input costs allow) stays finite.
  const Dimensions d2{4, {2, 2}, 4};
  Game g2 = random_game(d2, 7);
  for (int i = 0; i < 2; ++i)
    for (int t = 0; t <= 4; ++t) g2.Q(i, t) = -50.0 * MatrixXd::Identity(4, 4);
  Solver s2(d2);
  const SolveResult r2 = s2.solve(g2);
  CHECK(r2.ok);
  CHECK(r2.regularised > 0);
  for (int t = 0; t < 4; ++t) {
    CHECK(s2.P(t).allFinite());
    CHECK(s2.alpha(t).allFinite());
  }
}

TEST_CASE("gains-only mode gives the same gains as the full recursion") {
  for (int T : {1, 2, 3, 7}) {
    CAPTURE(T);
    const Dimensions d{8, {2, 2, 2, 2}, T};
    const Game g = random_game(d, 50 + static_cast<uint64_t>(T));
    Solver full(d);
    SolverOptions lean_opt;
    lean_opt.values_at_start = false;
    Solver lean(d, lean_opt);
    REQUIRE(full.solve(g).ok);
    REQUIRE(lean.solve(g).ok);
    for (int t = 0; t < T; ++t) {
      CHECK((full.P(t) - lean.P(t)).cwiseAbs().maxCoeff() < 1e-10 * (1 + full.P(t).norm()));
      CHECK((full.alpha(t) - lean.alpha(t)).cwiseAbs().maxCoeff() < 1e-10 * (1 + full.alpha(t).norm()));
    }
    if (T >= 2)
      for (int i = 0; i < 4; ++i)
        CHECK((full.zeta(i, 1) - lean.zeta(i, 1)).norm() < 1e-10 * (1 + full.zeta(i, 1).norm()));
  }
}

// Keeps only the rows `keep(i, t, row)` of each player's B_i(t) (the others
// zero): inputs that drive only some states, as in the racing game.
template <typename Keep>
Game with_sparse_inputs(Game g, Keep keep) {
  for (int t = 0; t < g.horizon(); ++t)
    for (int i = 0; i < g.players(); ++i)
      for (int row = 0; row < g.states(); ++row)
        if (!keep(i, t, row)) g.B(t, i).row(row).setZero();
  return g;
}

void check_same_solution(const Solver& a, const Solver& b, int players, int horizon, bool values) {
  const auto close = [](const auto& x, const auto& y) {
    return (x - y).cwiseAbs().maxCoeff() <= 1e-10 * (1.0 + y.cwiseAbs().maxCoeff());
  };
  for (int t = 0; t < horizon; ++t) {
    CAPTURE(t);
    CHECK(close(a.P(t), b.P(t)));
    CHECK(close(a.alpha(t), b.alpha(t)));
  }
  if (!values) return;
  for (int i = 0; i < players; ++i)
    for (int t = 0; t <= horizon; ++t) {
      CHECK(close(a.Z(i, t), b.Z(i, t)));
      CHECK(close(a.zeta(i, t), b.zeta(i, t)));
      CHECK(std::abs(a.value_constant(i, t) - b.value_constant(i, t)) <=
            1e-10 * (1.0 + std::abs(b.value_constant(i, t))));
    }
}

TEST_CASE("the structured path (input rows, Z(2) as an operator) equals the general dense path") {
  // Racing shape (player i drives rows 4i+2, 4i+3), overlapping row ranges
  // with zero rows inside them, a player driving nothing at one stage, and
  // dense B; each in full and gains-only mode against structured = false.
  const auto racing = [](int i, int, int row) { return row == 4 * i + 2 || row == 4 * i + 3; };
  const auto overlapping = [](int i, int t, int row) { return row == 3 * i || row == 3 * i + 4 || (t == 1 && i == 0); };
  const auto idle = [](int i, int t, int row) { return !(i == 2 && t == 0) && row >= 4 * i && row < 4 * i + 4; };
  const auto dense = [](int, int, int) { return true; };
  for (int T : {1, 2, 3, 4, 7}) {
    const Dimensions d{16, {2, 2, 2, 2}, T};
    const Game base = random_game(d, 70 + static_cast<uint64_t>(T));
    const std::vector<Game> games = {with_sparse_inputs(base, racing), with_sparse_inputs(base, overlapping),
                                     with_sparse_inputs(base, idle), with_sparse_inputs(base, dense)};
    for (size_t k = 0; k < games.size(); ++k)
      for (bool values : {true, false}) {
        CAPTURE(T);
        CAPTURE(k);
        CAPTURE(values);
        SolverOptions fast, general;
        fast.values_at_start = general.values_at_start = values;
        general.structured = false;
        Solver a(d, fast), b(d, general);
        REQUIRE(a.solve(games[k]).ok);
        REQUIRE(b.solve(games[k]).ok);
        check_same_solution(a, b, d.players(), T, values);
        if (!values && T >= 2)
          for (int i = 0; i < d.players(); ++i)
            CHECK((a.zeta(i, 1) - b.zeta(i, 1)).norm() < 1e-10 * (1 + b.zeta(i, 1).norm()));
      }
  }
  // The structured gains are not the general ones by accident: the sparse
  // game's gains differ from the dense game's.
  const Dimensions d{16, {2, 2, 2, 2}, 3};
  const Game base = random_game(d, 73);
  Solver a(d), b(d);
  a.solve(with_sparse_inputs(base, racing));
  b.solve(base);
  CHECK((a.P(0) - b.P(0)).cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("solve() does not allocate after construction" * doctest::skip(kSanitized)) {
  const Dimensions d{16, {2, 2, 2, 2}, 10};
  const Game g = random_game(d, 3);
  Solver solver(d);
  solver.solve(g);  // warm-up
  const long before = g_allocations.load();
  for (int k = 0; k < 5; ++k) solver.solve(g);
  const long after = g_allocations.load();
  CHECK(after - before == 0);
  // Sanity check of the counter itself: an Eigen matrix and a std::vector
  // are both seen.
  const long b2 = g_allocations.load();
  {
    const MatrixXd m = MatrixXd::Zero(8, 8);
    CHECK(m.rows() == 8);
  }
  CHECK(g_allocations.load() - b2 == 1);
  {
    std::vector<int> v(10);
    CHECK(v.size() == 10);
  }
  CHECK(g_allocations.load() - b2 == 2);
  // A concave solve (regularisation path) does not allocate either.
  Game gc = g;
  for (int i = 0; i < 4; ++i) gc.Q(i, 10) = -100.0 * MatrixXd::Identity(16, 16);
  solver.solve(gc);
  const long b3 = g_allocations.load();
  const SolveResult rc = solver.solve(gc);
  CHECK(rc.regularised > 0);
  CHECK(g_allocations.load() - b3 == 0);
  // Nor does the gains-only mode.
  SolverOptions lean_opt;
  lean_opt.values_at_start = false;
  Solver lean(d, lean_opt);
  lean.solve(g);
  const long b4 = g_allocations.load();
  lean.solve(g);
  lean.solve(gc);
  CHECK(g_allocations.load() - b4 == 0);
  // Nor the structured path's operator (gains-only, T = 3) on sparse inputs.
  const Dimensions d3{16, {2, 2, 2, 2}, 3};
  Game g3 = random_game(d3, 4);
  for (int t = 0; t < 3; ++t)
    for (int i = 0; i < 4; ++i) g3.B(t, i).topRows(4 * i).setZero();
  Solver lean3(d3, lean_opt);
  lean3.solve(g3);
  const long b5 = g_allocations.load();
  lean3.solve(g3);
  CHECK(g_allocations.load() - b5 == 0);
}
