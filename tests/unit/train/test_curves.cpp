// The training curves' legend names (tools/train/curves.h).
#include <doctest/doctest.h>

#include "tools/train/curves.h"

using pitwall::train::run_name;

TEST_CASE("a run's own log is named by its folder, any other log by its file") {
  CHECK(run_name("runs/mcts-rl-line/log.jsonl") == "mcts-rl-line");
  CHECK(run_name("/abs/runs/e2e/log.jsonl") == "e2e");
  CHECK(run_name("docs/results/training/generated/mcts-rl-traffic.jsonl") == "mcts-rl-traffic");
  CHECK(run_name("fixed-rl.jsonl") == "fixed-rl");
  CHECK(run_name("runs/x/old-log.jsonl") == "old-log");
}
