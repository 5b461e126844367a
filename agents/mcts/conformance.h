// Conformance of a game to the mcts::Game contract, checked by random play
// (the random-simulation test of game libraries): every game handed to
// mcts::Search should pass it, whatever it models. The checks:
//   - num_players() in [1, kMaxPlayers] and constant during play;
//   - a non-terminal state has a player to move in [0, num_players()) and
//     1..kMaxActions distinct legal actions, listed the same way every time;
//   - a copy is independent: playing on it leaves the original as it was;
//   - play ends within `max_moves`; terminal returns are finite for every
//     player, and replaying the same moves gives bit-identical returns;
//   - when all that holds, a search from the root returns one of the root's
//     legal actions.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "agents/mcts/rng.h"
#include "agents/mcts/uct.h"

namespace pitwall::mcts {

namespace detail {

template <Game G>
std::vector<Action> legal_list(const G& g) {
  Action buf[G::kMaxActions];
  const int n = g.legal_actions(buf);
  return std::vector<Action>(buf, buf + std::clamp(n, 0, static_cast<int>(G::kMaxActions)));
}

// Problems of one non-terminal state; empty when it conforms.
template <Game G>
std::string state_violation(const G& g, int players) {
  if (g.num_players() != players) return "num_players changed during play";
  if (g.current_player() < 0 || g.current_player() >= players) return "current_player out of range";
  Action buf[G::kMaxActions];
  const int n = g.legal_actions(buf);
  if (n < 1 || n > G::kMaxActions) return "non-terminal state with " + std::to_string(n) + " legal actions";
  std::vector<Action> sorted(buf, buf + n);
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return "a legal action listed twice";
  if (legal_list(g) != std::vector<Action>(buf, buf + n)) return "legal actions differ between two calls";
  return {};
}

template <Game G>
std::vector<double> terminal_returns(const G& g) {
  std::vector<double> r(static_cast<size_t>(g.num_players()));
  g.returns(r.data());
  return r;
}

// One random playout from `root`; the moves played go into `moves`.
template <Game G>
std::string playout_violation(const G& root, Rng& rng, int max_moves, std::vector<Action>& moves) {
  const int players = root.num_players();
  G g = root;
  for (int m = 0; !g.terminal(); ++m) {
    if (m >= max_moves) return "no terminal state within " + std::to_string(max_moves) + " moves";
    if (std::string bad = state_violation(g, players); !bad.empty()) return bad;
    const std::vector<Action> legal = legal_list(g);
    const int player = g.current_player();
    const Action a = legal[rng.below(static_cast<uint32_t>(legal.size()))];
    G copy = g;
    copy.apply(a);
    if (legal_list(g) != legal || g.current_player() != player) return "playing on a copy changed the original";
    g = copy;
    moves.push_back(a);
  }
  for (double r : terminal_returns(g))
    if (!std::isfinite(r)) return "a terminal return is not finite";
  return {};
}

template <Game G>
std::string replay_violation(const G& root, const std::vector<Action>& moves, const G& played) {
  G again = root;
  for (Action a : moves) again.apply(a);
  if (!again.terminal()) return "replaying the moves does not reach a terminal state";
  const auto a = terminal_returns(again), b = terminal_returns(played);
  if (std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) != 0) return "replayed returns differ";
  return {};
}

}  // namespace detail

// Violations found over `playouts` random playouts from `root` (seeded), each
// prefixed with the playout number; empty when the game conforms.
template <Game G>
std::vector<std::string> conformance_violations(const G& root, int playouts, uint64_t seed, int max_moves = 10000) {
  std::vector<std::string> out;
  if (root.num_players() < 1 || root.num_players() > kMaxPlayers) return {"num_players out of range"};
  Rng rng(seed);
  for (int p = 0; p < playouts; ++p) {
    std::vector<Action> moves;
    std::string bad = detail::playout_violation(root, rng, max_moves, moves);
    if (bad.empty()) {
      G played = root;
      for (Action a : moves) played.apply(a);
      bad = detail::replay_violation(root, moves, played);
    }
    if (!bad.empty()) out.push_back("playout " + std::to_string(p) + ": " + bad);
  }
  if (out.empty() && !root.terminal()) {  // only a game that ends can be searched
    Search<G> search(Config{.seed = seed, .max_iterations = 200});
    const auto legal = detail::legal_list(root);
    if (std::find(legal.begin(), legal.end(), search.run(root).best_action) == legal.end())
      out.push_back("search: best action is not a legal action of the root");
  }
  return out;
}

}  // namespace pitwall::mcts
