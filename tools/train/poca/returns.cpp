#include "tools/train/poca/returns.h"

#include <stdexcept>
#include <string>

namespace pitwall::train::poca {

std::vector<double> lambda_returns(const std::vector<double>& reward, const std::vector<double>& next_value,
                                   double gamma, double lambda) {
  if (reward.size() != next_value.size())
    throw std::invalid_argument("lambda_returns: rewards and next values differ in length");
  std::vector<double> g(reward.size());
  for (size_t k = reward.size(); k-- > 0;) {
    const bool last = k + 1 == reward.size();
    g[k] = reward[k] + gamma * (last ? next_value[k] : (1.0 - lambda) * next_value[k] + lambda * g[k + 1]);
  }
  return g;
}

std::vector<AgentReturns> group_returns(int steps, int agents, const std::vector<uint8_t>& active,
                                        const std::vector<double>& reward, const std::vector<double>& group_value,
                                        double gamma, double lambda) {
  const auto at = [agents](int t, int i) {
    return static_cast<size_t>(t) * static_cast<size_t>(agents) + static_cast<size_t>(i);
  };
  if (active.size() != at(steps, 0) || reward.size() != at(steps, 0) ||
      group_value.size() != static_cast<size_t>(steps))
    throw std::invalid_argument("group_returns: sizes do not match steps x agents");
  std::vector<bool> anyone(static_cast<size_t>(steps + 1), false);
  for (int t = 0; t < steps; ++t)
    for (int i = 0; i < agents; ++i)
      if (active[at(t, i)]) anyone[static_cast<size_t>(t)] = true;
  std::vector<AgentReturns> out;
  for (int i = 0; i < agents; ++i) {
    AgentReturns a;
    a.agent = i;
    std::vector<double> r, next;
    for (int t = 0; t < steps; ++t) {
      if (!active[at(t, i)]) continue;
      if (!a.steps.empty() && a.steps.back() != t - 1)
        throw std::invalid_argument("group_returns: agent " + std::to_string(i) + " came back after leaving the group");
      a.steps.push_back(t);
      r.push_back(reward[at(t, i)]);
      next.push_back(anyone[static_cast<size_t>(t) + 1] ? group_value[static_cast<size_t>(t) + 1] : 0.0);
    }
    a.returns = lambda_returns(r, next, gamma, lambda);
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace pitwall::train::poca
