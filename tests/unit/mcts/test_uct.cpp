// UCT / max^n search on small abstract games where the exact answer is known.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "agents/mcts/rng.h"
#include "agents/mcts/uct.h"

using namespace pitwall::mcts;

namespace {

// A random game tree: `depth` moves, `branching` actions each, players move
// in turn 0, 1, ..., P-1, 0, ... Terminal payoffs per player are a hash of the
// move sequence mapped to [0, 1). Some actions are illegal (action 0 is always
// legal) so the legal-list order matters.
struct TreeGame {
  static constexpr int kMaxActions = 4;
  int players = 3;
  int depth = 4;
  int branching = 4;
  uint64_t salt = 1;
  int moves = 0;
  uint64_t code = 1;

  int num_players() const { return players; }
  int current_player() const { return moves % players; }
  bool terminal() const { return moves >= depth; }
  bool legal(int a) const {
    if (a == 0) return true;
    uint64_t h = code * 31 + salt * 7 + static_cast<uint64_t>(a);
    return (splitmix64(h) % 5) != 0;  // about 1 in 5 of actions 1..3 illegal
  }
  int legal_actions(Action* out) const {
    int n = 0;
    for (int a = 0; a < branching; ++a)
      if (legal(a)) out[n++] = a;
    return n;
  }
  void apply(Action a) {
    code = code * 8 + static_cast<uint64_t>(a) + 1;
    ++moves;
  }
  void returns(double* out) const {
    for (int p = 0; p < players; ++p) {
      uint64_t h = code * 1000003 + salt * 97 + static_cast<uint64_t>(p);
      out[p] = static_cast<double>(splitmix64(h) >> 11) * 0x1.0p-53;
    }
  }
};

struct Exact {
  std::vector<double> value;
  Action best = -1;
  double margin = 1.0;      // value gap of the root player's best move over its second best
  double min_margin = 1.0;  // smallest such gap at any node of the tree
};

// Exhaustive max^n: the player to move picks the child maximising its own
// return (ties: first legal action).
Exact maxn(const TreeGame& g) {
  Exact e;
  e.value.assign(static_cast<size_t>(g.players), 0.0);
  if (g.terminal()) {
    g.returns(e.value.data());
    return e;
  }
  Action acts[TreeGame::kMaxActions];
  const int n = g.legal_actions(acts);
  const int p = g.current_player();
  double best = -1.0, second = -1.0;
  for (int i = 0; i < n; ++i) {
    TreeGame c = g;
    c.apply(acts[i]);
    const Exact sub = maxn(c);
    e.min_margin = std::min(e.min_margin, sub.min_margin);
    const double v = sub.value[static_cast<size_t>(p)];
    if (v > best) {
      second = best;
      best = v;
      e.value = sub.value;
      e.best = acts[i];
    } else if (v > second) {
      second = v;
    }
  }
  e.margin = n > 1 ? best - second : 1.0;
  e.min_margin = std::min(e.min_margin, e.margin);
  return e;
}

// A one-move bandit: action a has the deterministic return r[a].
struct Bandit {
  static constexpr int kMaxActions = 3;
  double r[3] = {0.9, 0.5, 0.2};
  int chosen = -1;
  int num_players() const { return 1; }
  int current_player() const { return 0; }
  bool terminal() const { return chosen >= 0; }
  int legal_actions(Action* out) const {
    for (int a = 0; a < 3; ++a) out[a] = a;
    return 3;
  }
  void apply(Action a) { chosen = a; }
  void returns(double* out) const { out[0] = r[chosen]; }
};

static_assert(Game<TreeGame>);
static_assert(Game<Bandit>);

}  // namespace

TEST_CASE("rng: deterministic, below(n) stays in range and is roughly uniform") {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 10; ++i) CHECK(a.next() == b.next());
  CHECK(Rng(42).next() != c.next());
  Rng r(7);
  int counts[6] = {};
  for (int i = 0; i < 60000; ++i) {
    const uint32_t x = r.below(6);
    REQUIRE(x < 6);
    ++counts[x];
  }
  for (int k = 0; k < 6; ++k) CHECK(std::abs(counts[k] - 10000) < 500);  // 5 sigma is about 450
}

TEST_CASE("UCT visit allocation follows mean + c sqrt(ln N / n) exactly (floating point)") {
  // With deterministic returns the selection is deterministic, so we can
  // replay the formula here. Expansion first visits 0, 1, 2 in order; then
  // each iteration picks argmax r[a] + c sqrt(ln N / n_a) (ties: first).
  const double c = 0.5;
  const int iterations = 200;
  Config cfg;
  cfg.max_iterations = iterations;
  cfg.exploration = c;
  Search<Bandit> search(cfg);
  const Result res = search.run(Bandit{});
  const double r[3] = {0.9, 0.5, 0.2};
  int n[3] = {1, 1, 1};
  for (int N = 3; N < iterations; ++N) {
    int pick = 0;
    double best = -1e9;
    for (int a = 0; a < 3; ++a) {
      const double u = r[a] + c * std::sqrt(std::log(static_cast<double>(N)) / n[a]);
      if (u > best) {
        best = u;
        pick = a;
      }
    }
    ++n[pick];
  }
  REQUIRE(res.root_children.size() == 3);
  for (int a = 0; a < 3; ++a) {
    CAPTURE(a);
    CHECK(res.root_children[static_cast<size_t>(a)].action == a);
    CHECK(res.root_children[static_cast<size_t>(a)].visits == static_cast<uint32_t>(n[a]));
    CHECK(res.root_children[static_cast<size_t>(a)].mean == doctest::Approx(r[a]));
  }
  // The worst arm is still explored (sqrt(ln N / n) keeps growing), and the
  // best arm dominates. With the defective mean + ln(N / n) (no root,
  // integer division) the counts differ: e.g. ln(200/1) = 5.3 would force
  // far more visits of arm 2.
  CHECK(n[2] >= 2);
  CHECK(n[0] > n[1]);
  CHECK(res.best_action == 0);
  CHECK(res.root_visits == static_cast<uint32_t>(iterations));
}

TEST_CASE("MCTS with enough budget returns the exact max^n first move") {
  // Games of 2 and 3 players, 2 to 4 moves deep, up to 4 actions a move;
  // the answer is the brute-force max^n above. UCT's value of an inner node
  // is a visit-weighted mixture over its children, which approaches the max^n
  // value only once the suboptimal children's visits (about c^2 ln N / gap^2)
  // are small against the node's, so near-ties anywhere in the tree need
  // unbounded budgets (with gaps of 0.1, 1 game in 150 still starves the
  // right root move at 400k iterations): we take the games whose every
  // decision has a gap of at least 0.15 (65 of the 1800 generated) and
  // require all of them exact.
  int checked = 0;
  for (uint64_t salt = 1; salt <= 300; ++salt) {
    for (int players : {2, 3}) {
      for (int depth : {2, 3, 4}) {
        TreeGame g;
        g.players = players;
        g.depth = depth;
        g.salt = salt;
        const Exact exact = maxn(g);
        if (exact.min_margin < 0.15) continue;
        Config cfg;
        cfg.seed = salt;
        cfg.max_iterations = 100000;
        cfg.exploration = 1.0;
        Search<TreeGame> search(cfg);
        const Result r = search.run(g);
        CAPTURE(salt);
        CAPTURE(players);
        CAPTURE(depth);
        CHECK(r.root_player == 0);
        CHECK(r.best_action == exact.best);
        REQUIRE(!r.principal_variation.empty());
        // The most visited path is the max^n line, so its last step's mean is
        // the exact terminal return of the player who moved last.
        const auto& last = r.principal_variation.back();
        if (static_cast<int>(r.principal_variation.size()) == depth)
          CHECK(last.mean == doctest::Approx(exact.value[static_cast<size_t>(last.player)]));
        ++checked;
      }
    }
  }
  CHECK(checked >= 60);
}

TEST_CASE("one seed gives identical results, another seed differs") {
  TreeGame g;
  g.players = 3;
  g.depth = 4;
  g.salt = 5;
  Config cfg;
  cfg.max_iterations = 3000;
  cfg.seed = 11;
  Search<TreeGame> a(cfg), b(cfg);
  const Result ra = a.run(g), rb = b.run(g);
  REQUIRE(ra.root_children.size() == rb.root_children.size());
  for (size_t i = 0; i < ra.root_children.size(); ++i) {
    CHECK(ra.root_children[i].action == rb.root_children[i].action);
    CHECK(ra.root_children[i].visits == rb.root_children[i].visits);
    CHECK(ra.root_children[i].mean == rb.root_children[i].mean);  // bit-identical
  }
  REQUIRE(ra.principal_variation.size() == rb.principal_variation.size());
  for (size_t i = 0; i < ra.principal_variation.size(); ++i)
    CHECK(ra.principal_variation[i].action == rb.principal_variation[i].action);
  CHECK(ra.nodes == rb.nodes);

  // Rollouts are random, so another seed changes the statistics somewhere.
  cfg.seed = 12;
  Search<TreeGame> c(cfg);
  const Result rc = c.run(g);
  bool differs = rc.nodes != ra.nodes;
  for (size_t i = 0; i < std::min(ra.root_children.size(), rc.root_children.size()); ++i)
    differs = differs || ra.root_children[i].mean != rc.root_children[i].mean;
  CHECK(differs);
}

TEST_CASE("the node pool cap holds and the search keeps simulating when full") {
  TreeGame g;
  g.players = 2;
  g.depth = 10;
  g.salt = 3;
  Config cfg;
  cfg.max_iterations = 5000;
  cfg.max_nodes = 64;
  Search<TreeGame> search(cfg);
  const Result r = search.run(g);
  CHECK(r.nodes == 64);
  CHECK(search.num_nodes() == 64);
  CHECK(r.pool_full);
  CHECK(r.iterations == 5000);
  CHECK(r.root_visits == 5000);  // every iteration was simulated and backed up
  uint32_t sum = 0;
  for (const auto& c : r.root_children) sum += c.visits;
  CHECK(sum == 5000);
  // Without the cap the same budget grows one node per iteration (minus
  // iterations that reached a terminal inside the tree, rare at depth 10).
  cfg.max_nodes = 1 << 20;
  Search<TreeGame> free_search(cfg);
  CHECK(free_search.run(g).nodes > 4000);
}

TEST_CASE("tree reuse: advance keeps the played child's subtree and resume continues it") {
  TreeGame g;
  g.players = 3;
  g.depth = 5;
  g.salt = 9;
  Config cfg;
  cfg.max_iterations = 4000;
  Search<TreeGame> search(cfg);
  const Result r = search.run(g);
  const Action played = r.best_action;
  const uint32_t child_visits = search.visits_at({played});
  const auto grandchildren = search.children_at({played});
  REQUIRE(child_visits > 100);
  REQUIRE(!grandchildren.empty());
  const size_t before = search.num_nodes();

  CHECK(search.advance(played));
  CHECK(search.root_visits() == child_visits);
  const auto now = search.root_children();
  REQUIRE(now.size() == grandchildren.size());
  for (size_t i = 0; i < now.size(); ++i) {
    CHECK(now[i].action == grandchildren[i].action);
    CHECK(now[i].visits == grandchildren[i].visits);
    CHECK(now[i].mean == grandchildren[i].mean);
  }
  CHECK(search.num_nodes() < before);  // other branches dropped
  CHECK(search.root_state().moves == 1);
  CHECK(search.root_state().current_player() == 1);

  const Result more = search.resume();
  CHECK(more.root_visits == child_visits + 4000);
  CHECK(more.root_player == 1);

  // Advancing along an action that was never expanded restarts the tree.
  Search<TreeGame> fresh(
      Config{.seed = 1, .max_iterations = 1, .max_seconds = 0.0, .exploration = 1.0, .max_nodes = 16});
  fresh.run(g);  // one iteration expands only the first legal action (0)
  Action acts[4];
  const int n = g.legal_actions(acts);
  REQUIRE(n >= 2);
  CHECK_FALSE(fresh.advance(acts[1]));
  CHECK(fresh.num_nodes() == 1);
  CHECK(fresh.root_state().moves == 1);
}

TEST_CASE("wall-time budget stops the search") {
  TreeGame g;
  g.players = 2;
  g.depth = 8;
  Config cfg;
  cfg.max_iterations = 0;
  cfg.max_seconds = 0.02;
  Search<TreeGame> search(cfg);
  const Result r = search.run(g);
  CHECK(r.iterations > 0);
  CHECK(r.seconds >= 0.02);
  CHECK(r.seconds < 1.0);
}

TEST_CASE("a wall-time budget spent before the first iteration still searches") {
  // The pool's reservation (40 MB by default) alone can take longer than
  // this budget (it does under ASan); the clock is read after iterating.
  TreeGame g;
  g.players = 2;
  g.depth = 8;
  Config cfg;
  cfg.max_iterations = 0;
  cfg.max_seconds = 1e-9;
  Search<TreeGame> search(cfg);
  const Result r = search.run(g);
  CHECK(r.iterations >= 1);
  CHECK(r.iterations <= 64);
}
