// Training curves as SVG (the paper's appendix figure): reward, episode
// length and value loss against steps, one line per run.
#pragma once

#include <string>
#include <vector>

#include "proto/train.pb.h"

namespace pitwall::train {

struct Run {
  std::string name;
  std::vector<proto::TrainRecord> records;
};

// Reads a JSON-lines log written by pitwall-train; throws std::runtime_error
// naming the line that does not parse.
std::vector<proto::TrainRecord> read_log(const std::string& path);
// A log's name in the legend: its run folder's for a run's own log.jsonl
// (runs/mcts-rl/log.jsonl: "mcts-rl"), else the file's stem
// (docs/results/training/generated/mcts-rl-traffic.jsonl: "mcts-rl-traffic").
std::string run_name(const std::string& log_path);
std::string curves_svg(const std::vector<Run>& runs);

}  // namespace pitwall::train
