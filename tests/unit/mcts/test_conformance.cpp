// The generic conformance check of mcts::Game (agents/mcts/conformance.h):
// a conforming toy game passes, and each broken game is caught with the
// contract it breaks. The racing game runs the same check in its own tests.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <string>

#include "agents/mcts/conformance.h"

using namespace pitwall::mcts;

namespace {

// Two players take 1-3 from a pile of 10; whoever takes the last wins.
struct Nim {
  static constexpr int kMaxActions = 3;
  int pile = 10;
  int player = 0;
  int num_players() const { return 2; }
  int current_player() const { return player; }
  bool terminal() const { return pile == 0; }
  int legal_actions(Action* buf) const {
    int n = 0;
    for (int take = 1; take <= 3 && take <= pile; ++take) buf[n++] = take;
    return n;
  }
  void apply(Action a) {
    pile -= a;
    if (pile > 0) player = 1 - player;
  }
  void returns(double* out) const {
    out[player] = 1.0;
    out[1 - player] = 0.0;
  }
};

// Claims no legal action while not terminal.
struct Stuck : Nim {
  int legal_actions(Action* buf) const { return pile > 5 ? Nim::legal_actions(buf) : 0; }
};

// Copies share the pile: playing on a copy changes the original.
struct Shared : Nim {
  std::shared_ptr<int> shared_pile = std::make_shared<int>(10);
  bool terminal() const { return *shared_pile <= 0; }
  int legal_actions(Action* buf) const {
    int n = 0;
    for (int take = 1; take <= 3 && take <= *shared_pile; ++take) buf[n++] = take;
    return n;
  }
  void apply(Action a) {
    *shared_pile -= a;
    player = 1 - player;
  }
};

// Never ends: taking never empties the pile.
struct Endless : Nim {
  void apply(Action) { player = 1 - player; }
};

// Returns NaN for the loser.
struct NanReturns : Nim {
  void returns(double* out) const {
    out[player] = 1.0;
    out[1 - player] = std::nan("");
  }
};

// Lists one action twice.
struct Twice : Nim {
  int legal_actions(Action* buf) const {
    buf[0] = 1;
    buf[1] = 1;
    return 2;
  }
};

template <class G>
std::string first_violation(const G& game) {
  const auto v = conformance_violations(game, 20, 7, 200);
  return v.empty() ? std::string() : v.front();
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("a conforming game passes the random-simulation check") {
  CHECK(conformance_violations(Nim{}, 200, 1).empty());
  Nim late;
  late.pile = 2;
  CHECK(conformance_violations(late, 50, 2).empty());
}

TEST_CASE("each broken contract is named") {
  CHECK(contains(first_violation(Stuck{}), "non-terminal state with 0 legal actions"));
  CHECK(contains(first_violation(Shared{}), "playing on a copy changed the original"));
  CHECK(contains(first_violation(Endless{}), "no terminal state within 200 moves"));
  CHECK(contains(first_violation(NanReturns{}), "a terminal return is not finite"));
  CHECK(contains(first_violation(Twice{}), "a legal action listed twice"));
}
