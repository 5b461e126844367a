#include "agents/racing_game/section_times.h"

#include <algorithm>
#include <stdexcept>

namespace pitwall::racing {

SectionTimes::SectionTimes(int checkpoints, double rate)
    : rate_(rate), correction_(static_cast<size_t>(std::max(checkpoints, 0)), 0.0) {
  if (checkpoints < 1) throw std::invalid_argument("SectionTimes: a track has at least one checkpoint");
  if (!(rate > 0.0 && rate <= 1.0)) throw std::invalid_argument("SectionTimes: rate must be in (0, 1]");
}

void SectionTimes::observe(const proto::KartState& me) {
  // checkpoint_times holds each checkpoint's latest passage: a section is
  // scored only while both its ends are within the last lap.
  const auto tau = static_cast<uint32_t>(correction_.size());
  for (auto it = predicted_.begin(); it != predicted_.end() && it->first <= me.passed();) {
    if (it->first + tau > me.passed() + 1) score(me, it->second);
    it = predicted_.erase(it);
  }
}

void SectionTimes::score(const proto::KartState& me, const Prediction& p) {
  const int n = me.checkpoint_times_size();
  if (static_cast<int>(std::max(p.from, p.to)) >= n) return;
  const double t0 = me.checkpoint_times(static_cast<int>(p.from)), t1 = me.checkpoint_times(static_cast<int>(p.to));
  if (t0 < 0.0 || t1 <= t0) return;
  const double equations = p.section_s - p.applied_s;
  if (!(equations > 0.0)) return;
  const double sample = std::clamp(t1 - t0 - equations, -0.5 * equations, 0.5 * equations);
  double& c = correction_[p.from];
  c += rate_ * (sample - c);
}

void SectionTimes::planned(const proto::Plan& plan) {
  const auto& w = plan.waypoints();
  for (int i = 1; i < w.size(); ++i) {
    const proto::Waypoint &a = w[i - 1], &b = w[i];
    if (b.passed() != a.passed() + 1 || a.checkpoint() >= correction_.size() || b.checkpoint() >= correction_.size())
      continue;
    predicted_[b.passed()] =
        Prediction{a.checkpoint(), b.checkpoint(), b.time() - a.time(), correction_[a.checkpoint()]};
  }
}

}  // namespace pitwall::racing
