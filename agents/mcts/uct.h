// Monte Carlo tree search (UCT) for multi-player turn-based games, max^n backup.
//
// Generic over any type satisfying the Game concept below; knows nothing of
// racing. One iteration: copy the root state, descend by UCT
//   mean_c + c * sqrt(ln N_parent / n_c)        (floating point throughout)
// from the point of view of the player to move at each node, expand one new
// child (the children of a node are created in the order of its legal action
// list, so the k-th child is legal[k] of the node's state), play the rollout
// policy to a terminal state, and back the per-player returns up: every node
// accumulates the return of the player who chose the action leading to it
// (max^n). The root player's best action is its most visited child.
//
// Budget: iterations and/or wall time (at least one); a wall-time budget
// makes at least one iteration (the clock is read every 64). Memory: the node pool
// has a cap (Config::max_nodes); when it is full the search stops expanding
// and keeps simulating (descending through the existing tree, rolling out from
// its frontier), so statistics keep improving at constant memory. Tree reuse:
// advance(a) re-roots the tree at the child reached by `a`, keeping (and
// compacting) its subtree; resume() continues searching it.
//
// Determinism: given the seed and an iteration budget the result is
// bit-identical. The inner loop does not allocate: the pool is reserved
// before the loop, actions go into a fixed buffer of Game::kMaxActions.
#pragma once

#include <chrono>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "agents/mcts/rng.h"

namespace pitwall::mcts {

using Action = int32_t;
inline constexpr int kMaxPlayers = 8;

// The game interface. legal_actions(buf) writes the legal actions of the
// player to move (at most G::kMaxActions, in a deterministic order) and
// returns their number; a non-terminal state must have at least one.
// returns(out) fills out[p] for every player p < num_players() at a terminal
// state: larger is better for p (returns of order 1 suit the default c).
template <class G>
concept Game = std::copyable<G> && requires(const G& cg, G& g, Action* buf, Action a, double* out) {
  { G::kMaxActions } -> std::convertible_to<int>;
  { cg.num_players() } -> std::convertible_to<int>;
  { cg.current_player() } -> std::convertible_to<int>;
  { cg.terminal() } -> std::convertible_to<bool>;
  { cg.legal_actions(buf) } -> std::convertible_to<int>;
  g.apply(a);
  cg.returns(out);
};

// Default rollout policy: uniform over the legal actions.
struct UniformRollout {
  template <class G>
  Action operator()(const G& game, Rng& rng, Action* buf) const {
    const int n = game.legal_actions(buf);
    return buf[rng.below(static_cast<uint32_t>(n))];
  }
};

struct Config {
  uint64_t seed = 1;
  int64_t max_iterations = 10000;      // 0: no iteration limit
  double max_seconds = 0.0;            // 0: no wall-time limit
  double exploration = 1.0;            // UCT constant c
  size_t max_nodes = size_t{1} << 20;  // node pool cap (40 bytes a node)
};

struct ChildStats {
  Action action = -1;
  uint32_t visits = 0;
  double mean = 0.0;  // mean return of the player who chose the action
};

struct PvStep {
  int player = -1;  // who chose the action
  Action action = -1;
  uint32_t visits = 0;
  double mean = 0.0;
};

struct Result {
  Action best_action = -1;  // most visited child of the root
  int root_player = -1;
  uint32_t root_visits = 0;
  std::vector<ChildStats> root_children;    // in expansion (legal-list) order
  std::vector<PvStep> principal_variation;  // most visited path from the root
  int64_t iterations = 0;                   // of this call
  size_t nodes = 0;                         // in the pool after the call
  bool pool_full = false;
  double seconds = 0.0;
};

template <Game G, class Rollout = UniformRollout>
class Search {
  static_assert(G::kMaxActions >= 1 && G::kMaxActions <= 32767, "mcts: kMaxActions out of range");

 public:
  explicit Search(Config config, Rollout rollout = {}) : config_(config), rollout_(rollout), rng_(config.seed) {
    if (config_.max_iterations <= 0 && config_.max_seconds <= 0.0)
      throw std::invalid_argument("mcts: a budget in iterations or seconds is required");
    if (config_.max_nodes < 1) throw std::invalid_argument("mcts: max_nodes must be at least 1");
    if (!(config_.exploration >= 0.0)) throw std::invalid_argument("mcts: exploration must be >= 0");
  }

  const Config& config() const { return config_; }
  void set_budget(int64_t iterations, double seconds) {
    config_.max_iterations = iterations;
    config_.max_seconds = seconds;
  }
  void reseed(uint64_t seed) { rng_.reseed(seed); }

  // Fresh tree from `root`, then search.
  Result run(const G& root) {
    if (root.num_players() < 1 || root.num_players() > kMaxPlayers)
      throw std::invalid_argument("mcts: 1 to kMaxPlayers players are supported");
    root_ = root;
    work_ = root;
    reset_tree();
    return resume();
  }

  // Continue searching the current tree (after run or advance).
  Result resume() {
    if (!root_) throw std::logic_error("mcts: resume() before run()");
    const auto start = std::chrono::steady_clock::now();
    if (config_.max_iterations > 0)
      nodes_.reserve(std::min(config_.max_nodes, nodes_.size() + static_cast<size_t>(config_.max_iterations) + 1));
    else
      nodes_.reserve(config_.max_nodes);
    int64_t done = 0;
    while (!root_->terminal()) {
      if (config_.max_iterations > 0 && done >= config_.max_iterations) break;
      // The clock is read every 64 iterations, never before the first: a
      // budget already spent on the pool's reservation still searches.
      if (config_.max_seconds > 0.0 && done > 0 && (done & 63) == 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= config_.max_seconds)
        break;
      iterate();
      ++done;
    }
    Result r = summarize();
    r.iterations = done;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }

  // Plays `action` at the root: the child's subtree becomes the tree (other
  // branches are dropped and the pool compacted). Returns false when the
  // child did not exist (the tree restarts from the new root state).
  bool advance(Action action) {
    if (!root_) throw std::logic_error("mcts: advance() before run()");
    int32_t found = -1;
    for (int32_t c = nodes_[0].first_child; c >= 0; c = nodes_[static_cast<size_t>(c)].next_sibling)
      if (nodes_[static_cast<size_t>(c)].action == action) found = c;
    root_->apply(action);
    if (found < 0) {
      reset_tree();
      return false;
    }
    // Breadth-first copy of the subtree into the spare pool; children keep
    // their relative order (expansion order = legal-list order).
    spare_.clear();
    spare_.reserve(nodes_.capacity());
    spare_.push_back(nodes_[static_cast<size_t>(found)]);
    spare_[0].parent = -1;
    spare_[0].player = -1;  // the new root: its own statistics are not used
    for (size_t i = 0; i < spare_.size(); ++i) {
      // spare_[i].first_child still refers to the old pool.
      int32_t prev_new = -1;
      for (int32_t c = spare_[i].first_child; c >= 0; c = nodes_[static_cast<size_t>(c)].next_sibling) {
        Node copy = nodes_[static_cast<size_t>(c)];
        copy.parent = static_cast<int32_t>(i);
        copy.next_sibling = -1;
        const int32_t idx = static_cast<int32_t>(spare_.size());
        spare_.push_back(copy);
        if (prev_new < 0)
          spare_[i].first_child_new = idx;
        else
          spare_[static_cast<size_t>(prev_new)].next_sibling = idx;
        prev_new = idx;
      }
      if (prev_new < 0) spare_[i].first_child_new = -1;
    }
    for (auto& n : spare_) n.first_child = n.first_child_new;
    nodes_.swap(spare_);
    return true;
  }

  const G& root_state() const { return *root_; }
  size_t num_nodes() const { return nodes_.size(); }
  uint32_t root_visits() const { return nodes_.empty() ? 0 : nodes_[0].visits; }
  // Statistics of the root's children (in expansion order).
  std::vector<ChildStats> root_children() const { return children_of(0); }
  // Statistics of the children of the node reached from the root by `path`
  // (empty when that node is not in the tree), and its visit count.
  std::vector<ChildStats> children_at(const std::vector<Action>& path) const {
    const int32_t n = find(path);
    return n < 0 ? std::vector<ChildStats>{} : children_of(n);
  }
  uint32_t visits_at(const std::vector<Action>& path) const {
    const int32_t n = find(path);
    return n < 0 ? 0 : nodes_[static_cast<size_t>(n)].visits;
  }

 private:
  struct Node {
    int32_t parent = -1;
    int32_t first_child = -1;
    int32_t next_sibling = -1;
    int32_t first_child_new = -1;  // scratch for compaction
    double total = 0.0;            // sum of returns of `player`
    uint32_t visits = 0;
    Action action = -1;      // action leading here
    int16_t num_legal = -1;  // of this node's state, -1 until known
    int16_t num_children = 0;
    int8_t player = -1;  // who chose `action`
  };

  void reset_tree() {
    nodes_.clear();
    nodes_.push_back(Node{});
  }

  void iterate() {
    *work_ = *root_;
    int32_t node = 0;
    while (!work_->terminal()) {
      Node& n = nodes_[static_cast<size_t>(node)];
      if (n.num_legal < 0 || n.num_children < n.num_legal) {
        if (nodes_.size() < config_.max_nodes) {
          const int count = work_->legal_actions(buf_);
          nodes_[static_cast<size_t>(node)].num_legal = static_cast<int16_t>(count);
          const Action a = buf_[nodes_[static_cast<size_t>(node)].num_children];
          node = add_child(node, a, work_->current_player());
          work_->apply(a);
          break;
        }
        if (n.num_children == 0) break;  // pool full: simulate from the frontier
      }
      node = select(node);
      work_->apply(nodes_[static_cast<size_t>(node)].action);
    }
    while (!work_->terminal()) work_->apply(rollout_(*work_, rng_, buf_));
    work_->returns(returns_);
    for (int32_t x = node; x >= 0; x = nodes_[static_cast<size_t>(x)].parent) {
      Node& n = nodes_[static_cast<size_t>(x)];
      ++n.visits;
      if (n.player >= 0) n.total += returns_[n.player];
    }
  }

  int32_t find(const std::vector<Action>& path) const {
    if (nodes_.empty()) return -1;
    int32_t node = 0;
    for (const Action a : path) {
      int32_t next = -1;
      for (int32_t c = nodes_[static_cast<size_t>(node)].first_child; c >= 0;
           c = nodes_[static_cast<size_t>(c)].next_sibling)
        if (nodes_[static_cast<size_t>(c)].action == a) next = c;
      if (next < 0) return -1;
      node = next;
    }
    return node;
  }

  int32_t add_child(int32_t parent, Action a, int player) {
    const int32_t idx = static_cast<int32_t>(nodes_.size());
    Node c;
    c.parent = parent;
    c.action = a;
    c.player = static_cast<int8_t>(player);
    // Prepend; expansion order is recovered from the (increasing) node index.
    c.next_sibling = nodes_[static_cast<size_t>(parent)].first_child;
    nodes_.push_back(c);
    Node& p = nodes_[static_cast<size_t>(parent)];
    p.first_child = idx;
    ++p.num_children;
    return idx;
  }

  int32_t select(int32_t node) const {
    const Node& n = nodes_[static_cast<size_t>(node)];
    const double log_n = std::log(static_cast<double>(std::max<uint32_t>(n.visits, 1)));
    double best = -std::numeric_limits<double>::infinity();
    int32_t pick = -1;
    for (int32_t c = n.first_child; c >= 0; c = nodes_[static_cast<size_t>(c)].next_sibling) {
      const Node& ch = nodes_[static_cast<size_t>(c)];
      const double v = static_cast<double>(ch.visits);
      const double u = ch.total / v + config_.exploration * std::sqrt(log_n / v);
      // >= : among equal values the earliest expanded (lowest index) wins,
      // since siblings are listed newest first.
      if (u >= best) {
        best = u;
        pick = c;
      }
    }
    return pick;
  }

  // Most visited child; ties: higher mean, then earlier expansion.
  int32_t most_visited(int32_t node) const {
    int32_t pick = -1;
    for (int32_t c = nodes_[static_cast<size_t>(node)].first_child; c >= 0;
         c = nodes_[static_cast<size_t>(c)].next_sibling) {
      const Node& ch = nodes_[static_cast<size_t>(c)];
      if (pick < 0) {
        pick = c;
        continue;
      }
      const Node& best = nodes_[static_cast<size_t>(pick)];
      const double m = ch.total / ch.visits, mb = best.total / best.visits;
      if (ch.visits > best.visits || (ch.visits == best.visits && (m > mb || (m == mb && c < pick)))) pick = c;
    }
    return pick;
  }

  std::vector<ChildStats> children_of(int32_t node) const {
    std::vector<ChildStats> out;
    if (nodes_.empty()) return out;
    for (int32_t c = nodes_[static_cast<size_t>(node)].first_child; c >= 0;
         c = nodes_[static_cast<size_t>(c)].next_sibling) {
      const Node& ch = nodes_[static_cast<size_t>(c)];
      out.insert(out.begin(), ChildStats{ch.action, ch.visits, ch.visits ? ch.total / ch.visits : 0.0});
    }
    return out;
  }

  Result summarize() const {
    Result r;
    r.root_player = root_->terminal() ? -1 : root_->current_player();
    r.root_visits = nodes_[0].visits;
    r.root_children = children_of(0);
    r.nodes = nodes_.size();
    r.pool_full = nodes_.size() >= config_.max_nodes;
    for (int32_t x = most_visited(0); x >= 0; x = most_visited(x)) {
      const Node& n = nodes_[static_cast<size_t>(x)];
      r.principal_variation.push_back(PvStep{n.player, n.action, n.visits, n.total / n.visits});
    }
    if (!r.principal_variation.empty()) r.best_action = r.principal_variation.front().action;
    return r;
  }

  Config config_;
  Rollout rollout_;
  Rng rng_;
  std::optional<G> root_, work_;
  std::vector<Node> nodes_, spare_;
  Action buf_[G::kMaxActions];
  double returns_[kMaxPlayers] = {};
};

}  // namespace pitwall::mcts
