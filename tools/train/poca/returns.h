// POCA's returns and advantages (Cohen et al. 2021, as in ML-Agents), kept
// apart from the networks so they can be checked by hand.
//
// A group (one team) is observed over steps t = 0..T-1; agent i acts at the
// steps where active[t][i] (from its first step until it reaches an
// absorbing state: an agent that finished leaves the group for good).
// group_value[t] is the centralised critic's V over the agents active at t.
//
// Each agent's lambda-return over its own steps bootstraps from the group's
// value of the next step, whoever is left in it:
//   G_t = r_t + gamma ((1 - lambda) V_{t+1} + lambda G_{t+1})   before its last step
//   G_t = r_t + gamma V_{t+1}                                  at its last step
// with V_{t+1} = 0 when no agent of the group is active at t+1 (the group's
// episode is over). So an agent that finished early is still credited with
// the rewards its team collects afterwards, through V of the remaining
// agents: the posthumous credit assignment.
// The advantage of agent i at t is G_t - b_t, b the counterfactual baseline
// Q(o_i, {o_j, a_j : j != i}).
#pragma once

#include <cstdint>
#include <vector>

namespace pitwall::train::poca {

// Lambda-returns of one reward sequence; next_value[t] = V(s_{t+1}) (0 if terminal).
std::vector<double> lambda_returns(const std::vector<double>& reward, const std::vector<double>& next_value,
                                   double gamma, double lambda);

struct AgentReturns {
  int agent = 0;
  std::vector<int> steps;       // the agent's active steps, in order
  std::vector<double> returns;  // G_t at those steps
};

// For every agent of a group: active[t * agents + i], reward[t * agents + i]
// (read at active steps only), group_value[t] (read where someone is active).
std::vector<AgentReturns> group_returns(int steps, int agents, const std::vector<uint8_t>& active,
                                        const std::vector<double>& reward, const std::vector<double>& group_value,
                                        double gamma, double lambda);

}  // namespace pitwall::train::poca
