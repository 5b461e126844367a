// Coupled Riccati recursion for the feedback Nash equilibrium of an N-player
// LQ game (equations in nash.h).
#include "agents/lq/nash.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace pitwall::lq {

int Dimensions::total_inputs() const {
  int m = 0;
  for (int k : inputs) m += k;
  return m;
}

int Dimensions::offset(int player) const {
  int m = 0;
  for (int k = 0; k < player; ++k) m += inputs[static_cast<size_t>(k)];
  return m;
}

namespace {

void check_dims(const Dimensions& d) {
  if (d.states < 1) throw std::invalid_argument("lq::Dimensions: states must be at least 1");
  if (d.horizon < 1) throw std::invalid_argument("lq::Dimensions: horizon must be at least 1");
  if (d.inputs.empty()) throw std::invalid_argument("lq::Dimensions: at least one player");
  for (size_t i = 0; i < d.inputs.size(); ++i)
    if (d.inputs[i] < 1)
      throw std::invalid_argument("lq::Dimensions: player " + std::to_string(i) + " needs at least one input");
}

// In place, without a temporary: M = (M + M') / 2.
void symmetrise(Eigen::MatrixXd& m) {
  for (Eigen::Index a = 0; a < m.rows(); ++a)
    for (Eigen::Index b = a + 1; b < m.cols(); ++b) {
      const double v = 0.5 * (m(a, b) + m(b, a));
      m(a, b) = v;
      m(b, a) = v;
    }
}

// The forward pass of eliminate(): S upper triangular, the same row
// operations on Y and y.
void forward_eliminate(Eigen::MatrixXd& S, Eigen::MatrixXd& Y, Eigen::VectorXd& y) {
  const Eigen::Index M = S.rows(), n = Y.cols();
  for (Eigen::Index k = 0; k < M; ++k) {
    Eigen::Index p = k;
    for (Eigen::Index r = k + 1; r < M; ++r)
      if (std::abs(S(r, k)) > std::abs(S(p, k))) p = r;
    if (p != k) {
      S.row(k).swap(S.row(p));
      Y.row(k).swap(Y.row(p));
      std::swap(y(k), y(p));
    }
    for (Eigen::Index r = k + 1; r < M; ++r) {
      const double f = S(r, k) / S(k, k);
      if (f == 0.0) continue;
      for (Eigen::Index c = k + 1; c < M; ++c) S(r, c) -= f * S(k, c);
      for (Eigen::Index c = 0; c < n; ++c) Y(r, c) -= f * Y(k, c);
      y(r) -= f * y(k);
    }
  }
}

// The back substitution of eliminate(), on the upper triangular S.
void back_substitute(const Eigen::MatrixXd& S, Eigen::MatrixXd& Y, Eigen::VectorXd& y) {
  const Eigen::Index M = S.rows(), n = Y.cols();
  for (Eigen::Index k = M - 1; k >= 0; --k) {
    for (Eigen::Index j = k + 1; j < M; ++j) {
      const double s = S(k, j);
      for (Eigen::Index c = 0; c < n; ++c) Y(k, c) -= s * Y(j, c);
      y(k) -= s * y(j);
    }
    const double d = S(k, k);
    for (Eigen::Index c = 0; c < n; ++c) Y(k, c) /= d;
    y(k) /= d;
  }
}

// Solves S X = Y and S x = y in place (X over Y, x over y; S is destroyed)
// by Gaussian elimination with partial pivoting. The coupled systems are
// small (M = 2N), where Eigen's blocked LU and triangular solves spent more
// in set-up than in arithmetic. A zero pivot gives non-finite results, which
// the caller reports; zero multipliers (block-structured S) are skipped.
void eliminate(Eigen::MatrixXd& S, Eigen::MatrixXd& Y, Eigen::VectorXd& y) {
  forward_eliminate(S, Y, y);
  back_substitute(S, Y, y);
}

}  // namespace

Game::Game(Dimensions dims) : dims_(std::move(dims)) {
  check_dims(dims_);
  for (int i = 0; i < dims_.players(); ++i) offsets_.push_back(dims_.offset(i));
  total_ = dims_.total_inputs();
  const int n = dims_.states, M = total_, T = dims_.horizon, N = dims_.players();
  A_.assign(static_cast<size_t>(T), Eigen::MatrixXd::Zero(n, n));
  B_.assign(static_cast<size_t>(T), Eigen::MatrixXd::Zero(n, M));
  c_.assign(static_cast<size_t>(T), Eigen::VectorXd::Zero(n));
  Q_.assign(static_cast<size_t>(N) * static_cast<size_t>(T + 1), Eigen::MatrixXd::Zero(n, n));
  l_.assign(static_cast<size_t>(N) * static_cast<size_t>(T + 1), Eigen::VectorXd::Zero(n));
  R_.assign(static_cast<size_t>(N) * static_cast<size_t>(T), Eigen::MatrixXd::Zero(M, M));
  r_.assign(static_cast<size_t>(N) * static_cast<size_t>(T), Eigen::VectorXd::Zero(M));
}

void Game::set_zero() {
  for (auto& m : A_) m.setZero();
  for (auto& m : B_) m.setZero();
  for (auto& v : c_) v.setZero();
  for (auto& m : Q_) m.setZero();
  for (auto& v : l_) v.setZero();
  for (auto& m : R_) m.setZero();
  for (auto& v : r_) v.setZero();
}

void Game::set_time_invariant_dynamics(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::VectorXd& c) {
  if (A.rows() != states() || A.cols() != states() || B.rows() != states() || B.cols() != total_ ||
      c.size() != states())
    throw std::invalid_argument("lq::Game::set_time_invariant_dynamics: wrong sizes");
  for (int t = 0; t < horizon(); ++t) {
    A_[idx(t)] = A;
    B_[idx(t)] = B;
    c_[idx(t)] = c;
  }
}

Solver::Solver(const Dimensions& dims, SolverOptions options) : dims_(dims), options_(options) {
  check_dims(dims_);
  const int n = dims_.states, T = dims_.horizon, N = dims_.players();
  M_ = dims_.total_inputs();
  for (int i = 0; i < N; ++i) offsets_.push_back(dims_.offset(i));
  P_.assign(static_cast<size_t>(T), Eigen::MatrixXd::Zero(M_, n));
  alpha_.assign(static_cast<size_t>(T), Eigen::VectorXd::Zero(M_));
  Z_.assign(static_cast<size_t>(N) * static_cast<size_t>(T + 1), Eigen::MatrixXd::Zero(n, n));
  zeta_.assign(static_cast<size_t>(N) * static_cast<size_t>(T + 1), Eigen::VectorXd::Zero(n));
  k_.assign(static_cast<size_t>(N) * static_cast<size_t>(T + 1), 0.0);
  lambda_.assign(static_cast<size_t>(N) * static_cast<size_t>(T), 0.0);
  int mmax = 0;
  for (int m : dims_.inputs) mmax = std::max(mmax, m);
  S_.setZero(M_, M_);
  Y_.setZero(M_, n);
  F_.setZero(n, n);
  BtZ_.setZero(mmax, n);
  ZF_.setZero(n, n);
  RP_.setZero(M_, n);
  H_.setZero(M_, M_);
  y_.setZero(M_);
  beta_.setZero(n);
  Zb_.setZero(n);
  Ra_.setZero(M_);
  for (int m : dims_.inputs) {
    // Eigen's LLT(size) leaves its status unset, and copying it (the
    // vector grows) reads that status: factorise the identity instead.
    llt_.emplace_back(Eigen::MatrixXd::Identity(m, m));
    Hi_.push_back(Eigen::MatrixXd::Zero(m, m));
    proj_.push_back(Eigen::MatrixXd::Zero(m, n));
  }
  PB_.setZero(M_, mmax);
  HPB_.setZero(M_, mmax);
  FB_.setZero(n, mmax);
  FBZ_.setZero(mmax, n);
  rows_.assign(static_cast<size_t>(N) * static_cast<size_t>(T), {0, n});
  full_rows_.assign(static_cast<size_t>(T), 1);
  implicit_z2_ = options_.structured && !options_.values_at_start && T >= 3;
  F2_.setZero(n, n);
  X_.setZero(n, mmax + 1);
  V_.setZero(n, mmax + 1);
  FX_.setZero(n, mmax + 1);
  ZFX_.setZero(n, mmax + 1);
  PX_.setZero(M_, mmax + 1);
  HPX_.setZero(M_, mmax + 1);
}

double Solver::value(int i, int t, const Eigen::VectorXd& x) const {
  return 0.5 * x.dot(Z(i, t) * x) + zeta(i, t).dot(x) + value_constant(i, t);
}

SolveResult Solver::solve(const Game& game) {
  if (game.states() != dims_.states || game.horizon() != dims_.horizon || game.dims().inputs != dims_.inputs)
    throw std::invalid_argument("lq::Solver::solve: the game's dimensions differ from the solver's");
  const int T = dims_.horizon, N = dims_.players();
  const bool lean = !options_.values_at_start;
  SolveResult result;
  set_terminal_values(game);
  find_input_rows(game);
  for (int t = T - 1; t >= 0; --t) {
    for (int i = 0; i < N; ++i) form_rows(game, i, t, result);
    solve_gains(t, result);
    close_loop(game, t);
    if (lean && t == 0) break;  // no values of stage 0 in gains-only mode
    for (int i = 0; i < N; ++i) {
      if (lean && t == 1 && implicit_z2_)
        project_first_stage_implicit(game, i);
      else if (lean && t == 1)
        project_first_stage(game, i);
      else if (implicit_z2_ && t == 2)
        update_zeta(game, i, t);
      else
        update_value(game, i, t);
    }
    if (implicit_z2_ && t == 2) F2_ = F_;  // Z_i(2)'s operator needs F(2)
  }
  last_regularised_ = result.regularised;
  total_regularised_ += result.regularised;
  return result;
}

void Solver::set_terminal_values(const Game& game) {
  const int T = dims_.horizon;
  for (int i = 0; i < dims_.players(); ++i) {
    Z_[vidx(i, T)] = game.Q(i, T);
    zeta_[vidx(i, T)] = game.l(i, T);
    k_[vidx(i, T)] = 0.0;
  }
}

void Solver::find_input_rows(const Game& game) {
  const int n = dims_.states;
  for (int t = 0; t < dims_.horizon; ++t) {
    bool full = true;
    for (int i = 0; i < dims_.players(); ++i) {
      int lo = 0, hi = n;
      if (options_.structured) {
        auto Bi = game.B(t).middleCols(offsets_[static_cast<size_t>(i)], dims_.inputs[static_cast<size_t>(i)]);
        lo = n;
        hi = 0;
        for (int r = 0; r < n; ++r)
          if ((Bi.row(r).array() != 0.0).any()) {
            lo = std::min(lo, r);
            hi = r + 1;
          }
        if (hi <= lo) lo = hi = 0;
      }
      rows_[ridx(i, t)] = {lo, hi - lo};
      full = full && hi - lo == n;
    }
    full_rows_[static_cast<size_t>(t)] = full ? 1 : 0;
  }
}

void Solver::input_value_rows(const Game& game, int i, int t) {
  const int oi = offsets_[static_cast<size_t>(i)], mi = dims_.inputs[static_cast<size_t>(i)];
  const auto [lo, w] = rows_[ridx(i, t)];
  auto Bi = game.B(t).block(lo, oi, w, mi);
  auto BtZ = BtZ_.topRows(mi);
  if (!options_.values_at_start && t == 0 && dims_.horizon >= 2) {
    BtZ = proj_[static_cast<size_t>(i)];  // B_i(0)'Z_i(1), formed at stage 1
  } else if (implicit_z2_ && t == 1) {
    apply_stage2_value(game, i, Bi, lo);  // (Z_i(2) B_i(1))' = B_i(1)'Z_i(2)
    BtZ = V_.leftCols(mi).transpose();
  } else {
    BtZ.noalias() = Bi.transpose().lazyProduct(Z_[vidx(i, t + 1)].middleRows(lo, w));
  }
}

void Solver::form_rows(const Game& game, int i, int t, SolveResult& result) {
  const int oi = offsets_[static_cast<size_t>(i)], mi = dims_.inputs[static_cast<size_t>(i)];
  const auto [lo, w] = rows_[ridx(i, t)];
  const Eigen::MatrixXd& B = game.B(t);
  const Eigen::MatrixXd& R = game.R(i, t);
  auto Bi = B.block(lo, oi, w, mi);  // player i's non-zero rows
  auto BtZ = BtZ_.topRows(mi);
  input_value_rows(game, i, t);

  // Convexity of player i's own problem: H_i = R_ii + B_i' Z_i B_i > 0.
  Eigen::MatrixXd& Hi = Hi_[static_cast<size_t>(i)];
  Hi.noalias() = BtZ.middleCols(lo, w).lazyProduct(Bi);
  Hi += R.block(oi, oi, mi, mi);
  symmetrise(Hi);
  const double lambda = convexify(i, result);
  lambda_[ridx(i, t)] = lambda;

  // S rows: [R_i + B'Z_i B]_{i,:} (+ lambda on the own block); Y, y rows.
  auto Srows = S_.middleRows(oi, mi);
  Srows = R.middleRows(oi, mi);
  if (full_rows_[static_cast<size_t>(t)]) {
    Srows.noalias() += BtZ.lazyProduct(B);
  } else {
    for (int j = 0; j < dims_.players(); ++j) {
      const int oj = offsets_[static_cast<size_t>(j)], mj = dims_.inputs[static_cast<size_t>(j)];
      const auto [lj, wj] = rows_[ridx(j, t)];
      Srows.middleCols(oj, mj).noalias() += BtZ.middleCols(lj, wj).lazyProduct(B.block(lj, oj, wj, mj));
    }
  }
  if (lambda > 0.0) Srows.middleCols(oi, mi).diagonal().array() += lambda;
  Y_.middleRows(oi, mi).noalias() = BtZ.lazyProduct(game.A(t));
  auto yi = y_.segment(oi, mi);
  yi = game.r(i, t).segment(oi, mi);
  yi.noalias() += BtZ * game.c(t);
  yi.noalias() += Bi.transpose() * zeta_[vidx(i, t + 1)].segment(lo, w);
}

double Solver::convexify(int i, SolveResult& result) {
  Eigen::MatrixXd& Hi = Hi_[static_cast<size_t>(i)];
  auto& llt = llt_[static_cast<size_t>(i)];
  llt.compute(Hi);
  if (llt.info() == Eigen::Success) return 0.0;
  double scale = 1.0;
  for (Eigen::Index k = 0; k < Hi.rows(); ++k) scale = std::max(scale, std::abs(Hi(k, k)));
  double lambda = 0.0;
  double trial = options_.initial_lambda * scale;
  bool pd = false;
  for (int d = 0; d < options_.max_doublings && std::isfinite(trial); ++d, trial *= 2.0) {
    Hi.diagonal().array() += trial - lambda;
    lambda = trial;
    llt.compute(Hi);
    if (llt.info() == Eigen::Success) {
      pd = true;
      break;
    }
  }
  if (!pd) result.ok = false;
  // One more doubling: smallest eigenvalue >= the last lambda that failed.
  Hi.diagonal().array() += lambda;
  lambda *= 2.0;
  ++result.regularised;
  return lambda;
}

void Solver::solve_gains(int t, SolveResult& result) {
  Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  Eigen::VectorXd& alpha = alpha_[static_cast<size_t>(t)];
  P = Y_;
  alpha = y_;
  eliminate(S_, P, alpha);
  if (!P.allFinite() || !alpha.allFinite()) result.ok = false;
}

void Solver::close_loop(const Game& game, int t) {
  const Eigen::MatrixXd& B = game.B(t);
  const Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  const Eigen::VectorXd& alpha = alpha_[static_cast<size_t>(t)];
  F_ = game.A(t);
  beta_ = game.c(t);
  if (full_rows_[static_cast<size_t>(t)]) {
    F_.noalias() -= B * P;
    beta_.noalias() -= B * alpha;
    return;
  }
  for (int j = 0; j < dims_.players(); ++j) {
    const int oj = offsets_[static_cast<size_t>(j)], mj = dims_.inputs[static_cast<size_t>(j)];
    const auto [lj, wj] = rows_[ridx(j, t)];
    F_.middleRows(lj, wj).noalias() -= B.block(lj, oj, wj, mj).lazyProduct(P.middleRows(oj, mj));
    beta_.segment(lj, wj).noalias() -= B.block(lj, oj, wj, mj) * alpha.segment(oj, mj);
  }
}

void Solver::effective_input_cost(const Game& game, int i, int t) {
  const int oi = offsets_[static_cast<size_t>(i)], mi = dims_.inputs[static_cast<size_t>(i)];
  H_ = game.R(i, t);
  const double lambda = lambda_[ridx(i, t)];
  if (lambda > 0.0) H_.block(oi, oi, mi, mi).diagonal().array() += lambda;
}

void Solver::project_first_stage(const Game& game, int i) {
  constexpr int t = 1;
  const int oi = offsets_[static_cast<size_t>(i)], mi = dims_.inputs[static_cast<size_t>(i)];
  const Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  const Eigen::VectorXd& alpha = alpha_[static_cast<size_t>(t)];
  const Eigen::MatrixXd& Zn = Z_[vidx(i, t + 1)];
  effective_input_cost(game, i, t);
  // Only what stage 0's gains need: B_i(0)'Z_i(1) and zeta_i(1).
  auto B0i = game.B(0).middleCols(oi, mi);
  auto& proj = proj_[static_cast<size_t>(i)];
  proj.noalias() = B0i.transpose() * game.Q(i, t);
  auto PB = PB_.leftCols(mi);
  auto HPB = HPB_.leftCols(mi);
  PB.noalias() = P * B0i;
  HPB.noalias() = H_.transpose() * PB;  // (PB)'H P = (H'PB)'P
  proj.noalias() += HPB.transpose() * P;
  auto FB = FB_.leftCols(mi);
  auto FBZ = FBZ_.topRows(mi);
  FB.noalias() = F_ * B0i;
  FBZ.noalias() = FB.transpose() * Zn;
  proj.noalias() += FBZ * F_;
  Eigen::VectorXd& z = zeta_[vidx(i, t)];
  Ra_.noalias() = H_ * alpha;
  Ra_ -= game.r(i, t);
  z = game.l(i, t);
  z.noalias() += P.transpose() * Ra_;
  Zb_.noalias() = Zn * beta_;
  Zb_ += zeta_[vidx(i, t + 1)];
  z.noalias() += F_.transpose() * Zb_;
}

void Solver::apply_stage2_value(const Game& game, int i, const Eigen::Ref<const Eigen::MatrixXd>& X, int lo) {
  constexpr int t = 2;
  const Eigen::Index w = X.rows(), k = X.cols();
  const Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  auto V = V_.leftCols(k);
  auto FX = FX_.leftCols(k);
  auto ZFX = ZFX_.leftCols(k);
  auto PX = PX_.leftCols(k);
  auto HPX = HPX_.leftCols(k);
  effective_input_cost(game, i, t);
  // Z_i(2) X = Q X + P'(H (P X)) + F'(Z_i(3) (F X)), X zero outside its rows.
  V.noalias() = game.Q(i, t).middleCols(lo, w).lazyProduct(X);
  PX.noalias() = P.middleCols(lo, w).lazyProduct(X);
  HPX.noalias() = H_.lazyProduct(PX);
  V.noalias() += P.transpose().lazyProduct(HPX);
  FX.noalias() = F2_.middleCols(lo, w).lazyProduct(X);
  ZFX.noalias() = Z_[vidx(i, t + 1)].lazyProduct(FX);
  V.noalias() += F2_.transpose().lazyProduct(ZFX);
}

void Solver::project_first_stage_implicit(const Game& game, int i) {
  constexpr int t = 1;
  const int oi = offsets_[static_cast<size_t>(i)], mi = dims_.inputs[static_cast<size_t>(i)];
  const auto [lo, w] = rows_[ridx(i, 0)];
  const Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  auto B0i = game.B(0).block(lo, oi, w, mi);
  // X = [F(1) B_i(0), beta(1)]; V = Z_i(2) X through the operator.
  X_.leftCols(mi).noalias() = F_.middleCols(lo, w).lazyProduct(B0i);
  X_.col(mi) = beta_;
  apply_stage2_value(game, i, X_.leftCols(mi + 1), 0);
  effective_input_cost(game, i, t);  // H_ = H_i(1) from here on
  // B_i(0)'Z_i(1) = B_i(0)'Q_i(1) + (P B_i(0))'H P + (Z_i(2) F B_i(0))'F.
  auto& proj = proj_[static_cast<size_t>(i)];
  proj.noalias() = B0i.transpose().lazyProduct(game.Q(i, t).middleRows(lo, w));
  auto PB = PB_.leftCols(mi);
  auto HPB = HPB_.leftCols(mi);
  PB.noalias() = P.middleCols(lo, w).lazyProduct(B0i);
  HPB.noalias() = H_.transpose().lazyProduct(PB);
  proj.noalias() += HPB.transpose().lazyProduct(P);
  proj.noalias() += V_.leftCols(mi).transpose().lazyProduct(F_);
  // zeta_i(1) = l + P'(H alpha - r) + F'(Z_i(2) beta + zeta_i(2)).
  Eigen::VectorXd& z = zeta_[vidx(i, t)];
  Ra_.noalias() = H_ * alpha_[static_cast<size_t>(t)];
  Ra_ -= game.r(i, t);
  z = game.l(i, t);
  z.noalias() += P.transpose() * Ra_;
  Zb_ = V_.col(mi);
  Zb_ += zeta_[vidx(i, t + 1)];
  z.noalias() += F_.transpose() * Zb_;
}

void Solver::update_zeta(const Game& game, int i, int t) {
  const Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  Eigen::VectorXd& z = zeta_[vidx(i, t)];
  effective_input_cost(game, i, t);
  // zeta = l + P'(R alpha - r) + F'(Z' beta + zeta'), as in update_value.
  Ra_.noalias() = H_ * alpha_[static_cast<size_t>(t)];
  Ra_ -= game.r(i, t);
  z = game.l(i, t);
  z.noalias() += P.transpose() * Ra_;
  Zb_.noalias() = Z_[vidx(i, t + 1)] * beta_;
  Zb_ += zeta_[vidx(i, t + 1)];
  z.noalias() += F_.transpose() * Zb_;
}

void Solver::update_value(const Game& game, int i, int t) {
  const Eigen::MatrixXd& P = P_[static_cast<size_t>(t)];
  const Eigen::VectorXd& alpha = alpha_[static_cast<size_t>(t)];
  const Eigen::MatrixXd& Zn = Z_[vidx(i, t + 1)];
  const Eigen::VectorXd& zn = zeta_[vidx(i, t + 1)];
  const Eigen::VectorXd& r = game.r(i, t);
  Eigen::MatrixXd& Z = Z_[vidx(i, t)];
  Eigen::VectorXd& z = zeta_[vidx(i, t)];
  effective_input_cost(game, i, t);
  // Z = Q + P'R P + F'Z' F
  RP_.noalias() = H_ * P;
  Z = game.Q(i, t);
  Z.noalias() += P.transpose() * RP_;
  ZF_.noalias() = Zn * F_;
  Z.noalias() += F_.transpose() * ZF_;
  symmetrise(Z);
  // zeta = l + P'(R alpha - r) + F'(Z' beta + zeta')
  Ra_.noalias() = H_ * alpha;
  const double quad_u = 0.5 * alpha.dot(Ra_);
  Ra_ -= r;
  z = game.l(i, t);
  z.noalias() += P.transpose() * Ra_;
  Zb_.noalias() = Zn * beta_;
  const double quad_x = 0.5 * beta_.dot(Zb_);
  Zb_ += zn;
  z.noalias() += F_.transpose() * Zb_;
  k_[vidx(i, t)] = k_[vidx(i, t + 1)] + quad_u - r.dot(alpha) + quad_x + zn.dot(beta_);
}

}  // namespace pitwall::lq
