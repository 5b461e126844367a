// N-player discrete-time linear-quadratic game: feedback Nash equilibrium by
// the coupled Riccati recursion (Basar & Olsder, Dynamic Noncooperative Game
// Theory, 2nd ed., Sec. 6.2, Corollary 6.1), time-varying data, affine terms.
//
// Joint state x (n), player i's input u_i (m_i), joint input u = [u_1; ...; u_N]
// (M = sum m_i). Stages t = 0 .. T-1, terminal t = T:
//
//   x_{t+1} = A_t x_t + sum_i B_{i,t} u_{i,t} + c_t          (B_t = [B_1 .. B_N], n x M)
//   J_i = sum_{t<T} [ 0.5 x'Q_{i,t} x + l_{i,t}'x + 0.5 u'R_{i,t} u + r_{i,t}'u ]
//         + 0.5 x_T'Q_{i,T} x_T + l_{i,T}'x_T
//
// R_{i,t} is player i's M x M cost on the JOINT input; its block (j, k) is
// R_ij when j == k (player i's cost on player j's input), and blocks j != k
// are cross products u_j' R u_k (zero in the usual formulation, allowed).
// r_{i,t} = [r_i1; ...; r_iN]. Every block is addressed through the same
// player order as B_t, so the cost and the dynamics can never disagree on
// who is who.
//
// Equilibrium (feedback, strategies u_i = -P_{i,t} x - alpha_{i,t}); value
// V_{i,t}(x) = 0.5 x'Z_{i,t} x + zeta_{i,t}'x + k_{i,t}, Z_{i,T} = Q_{i,T},
// zeta_{i,T} = l_{i,T}, k_{i,T} = 0. At stage t, with Z = Z_{i,t+1} etc.,
// player i's first-order condition in u_i (the others' strategies fixed) is
//   [R_i u + r_i]_i + B_i'(Z (A x + B u + c) + zeta) = 0,
// which for u = -P x - alpha and all x gives the coupled linear systems
//   S P = Y,  S alpha = y,   S (M x M): block row i = [R_i + B'Z_i B]_{i, :}
//                            (Gaussian elimination with partial pivoting)
//                            Y block row i = B_i' Z_i A,
//                            y block row i = B_i'(Z_i c + zeta_i) + [r_i]_i.
// Then with F = A - B P, beta = c - B alpha (closed loop x+ = F x + beta):
//   Z_i     = Q_i + P'R_i P + F'Z_i F
//   zeta_i  = l_i + P'(R_i alpha - r_i) + F'(Z_i beta + zeta_i)
//   k_i     = k_i + 0.5 alpha'R_i alpha - r_i'alpha + 0.5 beta'Z_i beta + zeta_i'beta.
//
// Convexity: player i's stage problem in u_i has Hessian
// H_i = [R_i]_ii + B_i'Z_i B_i; the equilibrium above is only a Nash
// equilibrium (each player minimising) when H_i is positive definite. Every
// stage checks it with a Cholesky factorisation (Eigen::LLT). When it fails
// (concave costs, e.g. the racing game's "push the others away" terms), the
// stage is regularised: lambda starts at
//   lambda0 = initial_lambda * max(1, max |diag H_i|)
// and doubles until H_i + lambda I is positive definite, then doubles once
// more, so the smallest eigenvalue of the regularised Hessian is at least the
// last lambda that failed (a margin of the size of the concavity removed,
// instead of a barely-PD, huge-gain Hessian). The regularisation is the cost
// 0.5 lambda |u_i|^2 added to player i's stage cost at that stage: it is used
// consistently in S and in the value recursion, so the result is the exact
// feedback Nash equilibrium of the regularised game. Each regularised
// (player, stage) pair is counted; see regularisations().
//
// Allocation: a Solver is sized at construction (n, m_i, T) and preallocates
// every matrix; solve() does not allocate (checked by the unit test that
// counts operator new calls).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <utility>
#include <vector>

namespace pitwall::lq {

// Index of (i, t) in a player-major array of `stages` entries per player.
inline size_t flat(int i, int stages, int t) {
  return static_cast<size_t>(i) * static_cast<size_t>(stages) + static_cast<size_t>(t);
}

// Problem sizes: n states, m_i inputs per player, T stages.
struct Dimensions {
  int states = 0;
  std::vector<int> inputs;  // one entry per player
  int horizon = 0;          // T >= 1

  int players() const { return static_cast<int>(inputs.size()); }
  int total_inputs() const;
  int offset(int player) const;  // first row of player's block in the joint input
};

// The game's data, time-varying. Every entry starts at zero.
class Game {
 public:
  explicit Game(Dimensions dims);  // throws std::invalid_argument on bad sizes

  const Dimensions& dims() const { return dims_; }
  int players() const { return dims_.players(); }
  int states() const { return dims_.states; }
  int horizon() const { return dims_.horizon; }
  int inputs(int i) const { return dims_.inputs[static_cast<size_t>(i)]; }
  int offset(int i) const { return offsets_[static_cast<size_t>(i)]; }
  int total_inputs() const { return total_; }

  // Dynamics, t in [0, T).
  Eigen::MatrixXd& A(int t) { return A_[idx(t)]; }
  const Eigen::MatrixXd& A(int t) const { return A_[idx(t)]; }
  Eigen::MatrixXd& B(int t) { return B_[idx(t)]; }  // joint n x M
  const Eigen::MatrixXd& B(int t) const { return B_[idx(t)]; }
  auto B(int t, int i) { return B_[idx(t)].middleCols(offset(i), inputs(i)); }
  auto B(int t, int i) const { return B_[idx(t)].middleCols(offset(i), inputs(i)); }
  Eigen::VectorXd& c(int t) { return c_[idx(t)]; }
  const Eigen::VectorXd& c(int t) const { return c_[idx(t)]; }

  // Player i's state cost, t in [0, T] (t = T: terminal).
  Eigen::MatrixXd& Q(int i, int t) { return Q_[qidx(i, t)]; }
  const Eigen::MatrixXd& Q(int i, int t) const { return Q_[qidx(i, t)]; }
  Eigen::VectorXd& l(int i, int t) { return l_[qidx(i, t)]; }
  const Eigen::VectorXd& l(int i, int t) const { return l_[qidx(i, t)]; }

  // Player i's input cost, t in [0, T): joint M x M matrix and its block R_ij.
  Eigen::MatrixXd& R(int i, int t) { return R_[ridx(i, t)]; }
  const Eigen::MatrixXd& R(int i, int t) const { return R_[ridx(i, t)]; }
  auto R(int i, int j, int t) { return R_[ridx(i, t)].block(offset(j), offset(j), inputs(j), inputs(j)); }
  auto R(int i, int j, int t) const { return R_[ridx(i, t)].block(offset(j), offset(j), inputs(j), inputs(j)); }
  Eigen::VectorXd& r(int i, int t) { return r_[ridx(i, t)]; }
  const Eigen::VectorXd& r(int i, int t) const { return r_[ridx(i, t)]; }
  auto r(int i, int j, int t) { return r_[ridx(i, t)].segment(offset(j), inputs(j)); }
  auto r(int i, int j, int t) const { return r_[ridx(i, t)].segment(offset(j), inputs(j)); }

  void set_zero();
  // The same data at every stage (time-invariant problems).
  void set_time_invariant_dynamics(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& c);

 private:
  size_t idx(int t) const { return static_cast<size_t>(t); }
  size_t qidx(int i, int t) const { return flat(i, dims_.horizon + 1, t); }
  size_t ridx(int i, int t) const { return flat(i, dims_.horizon, t); }

  Dimensions dims_;
  std::vector<int> offsets_;
  int total_ = 0;
  std::vector<Eigen::MatrixXd> A_, B_, Q_, R_;
  std::vector<Eigen::VectorXd> c_, l_, r_;
};

struct SolverOptions {
  double initial_lambda = 1e-6;  // relative to max(1, max |diag H_i|)
  int max_doublings = 200;       // lambda0 * 2^200 covers any finite concavity
  // false ("gains only", for controllers): the values of stages 0 and 1 are
  // not formed. Stage 0's gains need only B_i(0)'Z_i(1) and zeta_i(1), so
  // at stage 1 just those rows are computed,
  //   B_i'Z_i = B_i'Q_i + (R_i P B_i)'P + ((F B_i)'Z_i(2)) F   (O(m n^2), not O(n^3)),
  // and stage 0 forms no value at all. P, alpha (every stage) are identical;
  // Z, zeta, value_constant are then only valid for t >= 2 (zeta also for t = 1).
  bool values_at_start = true;
  // true (the default): two savings that change only the rounding, not the
  // equations. (1) Each player's inputs may drive only some states: the rows
  // of B_i(t) that are not all zero are found at every solve, and every
  // product with B_i (B_i'Z, B_i'Z B_j, B P) uses only the smallest row range
  // [lo, lo + w) holding them (the racing game: 2 of 16 rows). (2) In
  // gains-only mode with T >= 3, Z_i(2) is never formed: it is applied as an
  // operator to the three thin matrices stage 1 needs (B_i(1), F(1) B_i(0),
  // beta(1)),
  //   Z_i(2) X = Q_i(2) X + P(2)'(H_i(2) (P(2) X)) + F(2)'(Z_i(3) (F(2) X)),
  // about 1.3k multiply-adds per column instead of 11k per player to form it
  // (4 x 16 states). Z_i(2) equals the formed one up to its symmetrisation
  // (the same when Q and R are symmetric); Z, zeta, value_constant are then
  // valid for t >= 3 (zeta also for t = 1, 2). false: the general dense path
  // (every product over all rows, Z(2) formed), kept as the reference that
  // tests and `pitwall-bench lq` compare with.
  bool structured = true;
};

struct SolveResult {
  bool ok = true;       // false: a Hessian stayed indefinite (NaN/inf data) or S was singular
  int regularised = 0;  // (player, stage) pairs regularised in this solve
};

class Solver {
 public:
  explicit Solver(const Dimensions& dims, SolverOptions options = {});

  const Dimensions& dims() const { return dims_; }

  // Solves the game (whose dims must equal the solver's; throws
  // std::invalid_argument otherwise). Does not allocate.
  SolveResult solve(const Game& game);

  // Results of the last solve. P(t) is M x n (player i's gain = rows of its
  // block), alpha(t) is M; u_t = -P(t) x - alpha(t).
  const Eigen::MatrixXd& P(int t) const { return P_[static_cast<size_t>(t)]; }
  auto P(int t, int i) const {
    return P_[static_cast<size_t>(t)].middleRows(offsets_[static_cast<size_t>(i)],
                                                 dims_.inputs[static_cast<size_t>(i)]);
  }
  const Eigen::VectorXd& alpha(int t) const { return alpha_[static_cast<size_t>(t)]; }
  auto alpha(int t, int i) const {
    return alpha_[static_cast<size_t>(t)].segment(offsets_[static_cast<size_t>(i)],
                                                  dims_.inputs[static_cast<size_t>(i)]);
  }
  // Value of player i from stage t: 0.5 x'Z x + zeta'x + k, t in [0, T].
  const Eigen::MatrixXd& Z(int i, int t) const { return Z_[vidx(i, t)]; }
  const Eigen::VectorXd& zeta(int i, int t) const { return zeta_[vidx(i, t)]; }
  double value_constant(int i, int t) const { return k_[vidx(i, t)]; }
  double value(int i, int t, const Eigen::VectorXd& x) const;
  // Regularisation applied to player i at stage t in the last solve (0: none).
  double lambda(int i, int t) const { return lambda_[ridx(i, t)]; }

  int last_regularisations() const { return last_regularised_; }
  long total_regularisations() const { return total_regularised_; }  // over all solves

 private:
  size_t vidx(int i, int t) const { return flat(i, dims_.horizon + 1, t); }
  size_t ridx(int i, int t) const { return flat(i, dims_.horizon, t); }
  // The steps of solve(), in order. Z, zeta, k at t = T from the terminal cost.
  void set_terminal_values(const Game& game);
  // Player i's block rows of S, Y and y at stage t, after convexify().
  void form_rows(const Game& game, int i, int t, SolveResult& result);
  // The convexity check of H_i (in Hi_[i]) and its regularisation; returns lambda (0: none).
  double convexify(int i, SolveResult& result);
  // P_t, alpha_t from S P = Y, S alpha = y.
  void solve_gains(int t, SolveResult& result);
  // F = A - B P, beta = c - B alpha at stage t.
  void close_loop(const Game& game, int t);
  // H_ = R_i + lambda on player i's own block (the regularised input cost).
  void effective_input_cost(const Game& game, int i, int t);
  // Gains-only mode at t = 1: B_i(0)'Z_i(1) and zeta_i(1) only.
  void project_first_stage(const Game& game, int i);
  // The same with Z_i(2) as an operator (structured, T >= 3).
  void project_first_stage_implicit(const Game& game, int i);
  // V_.leftCols(X.cols()) = Z_i(2) X for X = rows [lo, lo + X.rows()) of a
  // matrix whose other rows are zero, Z_i(2) not formed (see structured).
  void apply_stage2_value(const Game& game, int i, const Eigen::Ref<const Eigen::MatrixXd>& X, int lo);
  // Player i's B_i'Z_i(t+1) (m_i x n) into BtZ_, from proj_, the operator or Z.
  void input_value_rows(const Game& game, int i, int t);
  // Per (player, stage) the row range of B_i(t)'s non-zero rows (all rows
  // when not structured); full_rows_[t]: every player's range is all rows.
  void find_input_rows(const Game& game);
  // zeta_i only at stage t (structured gains-only mode, t = 2).
  void update_zeta(const Game& game, int i, int t);
  // Z_i, zeta_i, k_i at stage t.
  void update_value(const Game& game, int i, int t);

  Dimensions dims_;
  SolverOptions options_;
  std::vector<int> offsets_;
  int M_ = 0;
  // Results.
  std::vector<Eigen::MatrixXd> P_, Z_;
  std::vector<Eigen::VectorXd> alpha_, zeta_;
  std::vector<double> k_, lambda_;
  // Workspace.
  Eigen::MatrixXd S_, Y_, F_, BtZ_, ZF_, RP_, H_;
  Eigen::VectorXd y_, beta_, Zb_, Ra_;
  std::vector<Eigen::MatrixXd> proj_;  // per player: B_i(0)' Z_i(1), m_i x n (gains-only mode)
  Eigen::MatrixXd PB_, HPB_, FB_, FBZ_;
  // Structured path: row ranges (first row, count) per (player, stage), F(2),
  // and the operator's thin matrices (n or M rows, m_max + 1 columns).
  std::vector<std::pair<int, int>> rows_;
  std::vector<char> full_rows_;
  bool implicit_z2_ = false;
  Eigen::MatrixXd F2_, X_, V_, FX_, ZFX_, PX_, HPX_;
  std::vector<Eigen::LLT<Eigen::MatrixXd>> llt_;  // one per player (size m_i)
  std::vector<Eigen::MatrixXd> Hi_;               // per player m_i x m_i
  int last_regularised_ = 0;
  long total_regularised_ = 0;
};

}  // namespace pitwall::lq
